<?xml version="1.0"?>
<!-- A small spring-driven hopping rover (paper §II.C, Fig. 5): body, a leg of two four-bar loops, a flat foot.
     Sagittal model: every joint turns about y; x is forward, z up. Total mass 1.38 kg.

     Where the numbers come from (the paper gives the mechanism's idea, not its dimensions):
     - body: 1.20 kg, 160 x 100 x 60 mm box (electronics, battery, spring and latch of a 1-2 kg rover);
       iyy = m (a^2 + c^2) / 12.
     - leg bars: 60 mm aluminium bars, 10 x 5 mm section, with bearings: 20 g (thigh, shin) and 15 g (rockers);
       iyy = m L^2 / 12 about their middle. 60 mm bars give the diamond a stroke of 2 L (cos 15 - cos 72.5 deg) = 80 mm.
     - knee bracket: 30 g aluminium plate carrying three pivots.
     - foot: the paper's plate, 150 x 50 mm (its DEM intruder), here 4 mm aluminium: 80 g.
     The loop closures (upper rocker to knee, lower rocker to foot) and the knee gear are in config/robot_rom.yaml:
     URDF is a tree and cannot close a loop. -->
<robot name="hopper">
  <!-- Colours for rviz (without them every link is drawn red). -->
  <material name="body_grey"><color rgba="0.35 0.38 0.42 1"/></material>
  <material name="leg_aluminium"><color rgba="0.78 0.80 0.83 1"/></material>
  <material name="bracket_blue"><color rgba="0.20 0.40 0.80 1"/></material>
  <material name="foot_orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="1.20"/>
      <inertia ixx="1.36e-3" ixy="0" ixz="0" iyy="2.92e-3" iyz="0" izz="3.56e-3"/>
    </inertial>
    <visual><origin xyz="0 0 0"/><geometry><box size="0.160 0.100 0.060"/></geometry><material name="body_grey"/></visual>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.160 0.100 0.060"/></geometry></collision>
  </link>

  <!-- Upper loop: body, thigh, knee bracket, upper rocker (a parallelogram: the bracket stays parallel to the body). -->
  <link name="thigh">
    <inertial><origin xyz="0 0 -0.03"/><mass value="0.020"/>
      <inertia ixx="6.0e-6" ixy="0" ixz="0" iyy="6.0e-6" iyz="0" izz="1.0e-7"/></inertial>
    <visual><origin xyz="0 0 -0.03"/><geometry><box size="0.010 0.005 0.060"/></geometry><material name="leg_aluminium"/></visual>
  </link>
  <joint name="hip" type="revolute">
    <parent link="base_link"/><child link="thigh"/>
    <origin xyz="0 0 -0.03"/><axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="50" velocity="100"/>
  </joint>

  <link name="upper_rocker">
    <inertial><origin xyz="0 0 -0.03"/><mass value="0.015"/>
      <inertia ixx="4.5e-6" ixy="0" ixz="0" iyy="4.5e-6" iyz="0" izz="1.0e-7"/></inertial>
    <visual><origin xyz="0 0 -0.03"/><geometry><box size="0.008 0.005 0.060"/></geometry><material name="leg_aluminium"/></visual>
  </link>
  <joint name="upper_rocker_joint" type="revolute">
    <parent link="base_link"/><child link="upper_rocker"/>
    <origin xyz="-0.025 0 -0.03"/><axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="50" velocity="100"/>
  </joint>

  <link name="knee">
    <inertial><origin xyz="-0.0125 0 0.0125"/><mass value="0.030"/>
      <inertia ixx="2.0e-6" ixy="0" ixz="0" iyy="3.0e-6" iyz="0" izz="2.0e-6"/></inertial>
    <visual><origin xyz="-0.0125 0 0.0125"/><geometry><box size="0.035 0.010 0.035"/></geometry><material name="bracket_blue"/></visual>
  </link>
  <joint name="knee_joint" type="revolute">
    <parent link="thigh"/><child link="knee"/>
    <origin xyz="0 0 -0.06"/><axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="50" velocity="100"/>
  </joint>

  <!-- Lower loop: knee bracket, shin, foot, lower rocker (a parallelogram: the foot stays parallel to the bracket).
       The shin is geared to the thigh at the knee (knee_ratio -1 in the config): the diamond's symmetry. -->
  <link name="shin">
    <inertial><origin xyz="0 0 -0.03"/><mass value="0.020"/>
      <inertia ixx="6.0e-6" ixy="0" ixz="0" iyy="6.0e-6" iyz="0" izz="1.0e-7"/></inertial>
    <visual><origin xyz="0 0 -0.03"/><geometry><box size="0.010 0.005 0.060"/></geometry><material name="leg_aluminium"/></visual>
  </link>
  <joint name="shin_joint" type="revolute">
    <parent link="knee"/><child link="shin"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="50" velocity="100"/>
  </joint>

  <link name="lower_rocker">
    <inertial><origin xyz="0 0 -0.03"/><mass value="0.015"/>
      <inertia ixx="4.5e-6" ixy="0" ixz="0" iyy="4.5e-6" iyz="0" izz="1.0e-7"/></inertial>
    <visual><origin xyz="0 0 -0.03"/><geometry><box size="0.008 0.005 0.060"/></geometry><material name="leg_aluminium"/></visual>
  </link>
  <joint name="lower_rocker_joint" type="revolute">
    <parent link="knee"/><child link="lower_rocker"/>
    <origin xyz="0 0 0.025"/><axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="50" velocity="100"/>
  </joint>

  <link name="foot">
    <inertial><origin xyz="0 0 -0.010"/><mass value="0.080"/>
      <inertia ixx="1.7e-5" ixy="0" ixz="0" iyy="1.5e-4" iyz="0" izz="1.67e-4"/></inertial>
    <visual><origin xyz="0 0 -0.010"/><geometry><box size="0.150 0.050 0.004"/></geometry><material name="foot_orange"/></visual>
    <collision><origin xyz="0 0 -0.010"/><geometry><box size="0.150 0.050 0.004"/></geometry></collision>
  </link>
  <joint name="ankle" type="revolute">
    <parent link="shin"/><child link="foot"/>
    <origin xyz="0 0 -0.06"/><axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="50" velocity="100"/>
  </joint>
</robot>
