<?xml version="1.0"?>
<!-- The paper's intruder: a 150 x 50 mm plate (10 mm thick, steel). Its frame "plate" is the centre of the
     bottom face, as published on /tf by terrain_sim; hop.launch loads it as robot_description for plate runs, so rviz
     draws the plate (with plate_frame:=NAME, rename the link to match). -->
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
      <material name="steel"><color rgba="0.55 0.58 0.62 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.005"/>
      <geometry><box size="0.150 0.050 0.010"/></geometry>
    </collision>
  </link>
</robot>
