<?xml version="1.0"?>
<!-- The paper's intruder: a 150 x 50 mm plate (10 mm thick, steel). Its frame "plate" is the centre of the
     bottom face, as published on /tf by terrain_sim; load as robot_description to see it in rviz. -->
<robot name="plate">
  <link name="plate">
    <inertial>
      <origin xyz="0 0 0.005"/>
      <mass value="0.585"/>
      <inertia ixx="1.27e-4" ixy="0" ixz="0" iyy="1.10e-3" iyz="0" izz="1.22e-3"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.005"/>
      <geometry><box size="0.150 0.050 0.010"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.005"/>
      <geometry><box size="0.150 0.050 0.010"/></geometry>
    </collision>
  </link>
</robot>
