<!-- One kick-off on the simulated terrain, recorded to a bag. Defaults: the paper's 500 N, 0.1 s half sine at 60 deg
     pushing the plate on the reduced-order terrain. robot:=true runs the spring-driven hopping robot instead (its
     URDF, config/robot_rom.yaml, tf and joint_states); with backend:=dem its foot stands on the DEM bed
     (config/robot_dem.yaml). The launch ends when the simulator has finished max_trials.
     Each node's private parameters are cleared first, so a launch never inherits those of an earlier run. -->
<launch>
  <arg name="robot" default="false" doc="true: the hopping robot (config/robot_rom.yaml) instead of the plate"/>
  <arg name="angle_deg" default="60" doc="drive axis (robot: kick-off angle) from the horizontal, (0, 90] deg"/>
  <arg name="f_max" default="500" doc="peak drive force [N] (robot: only with drive:=profile)"/>
  <arg name="t_end" default="0.1" doc="duration of the half sine [s]"/>
  <arg name="drive" default="default" doc="robot: default (the config's) | spring | profile (leg actuator follows the half sine)"/>
  <arg name="backend" default="rom" doc="rom | dem picks the default config (plate: plate_rom.yaml | dem_quick.yaml; robot: robot_rom.yaml | robot_dem.yaml)"/>
  <arg name="config" default="$(eval find('granular_hopper') + '/config/' + {('true', 'rom'): 'robot_rom.yaml', ('true', 'dem'): 'robot_dem.yaml', ('false', 'rom'): 'plate_rom.yaml', ('false', 'dem'): 'dem_quick.yaml'}[(str(arg('robot')).lower(), arg('backend'))])" doc="scenario YAML"/>
  <arg name="urdf" default="$(find granular_hopper)/urdf/hopper.urdf" doc="robot: URDF, used by the simulator and as robot_description"/>
  <arg name="particles_rate" default="50" doc="DEM: sim-time rate of /terrain/particles [Hz]; 0: never"/>
  <arg name="friction" default="config" doc="config (the config's terrain.friction.mode) | fixed | power | table: overrides it"/>
  <arg name="friction_table" default="none" doc="none, or a mu(theta) table file (angle_deg, mu), e.g. a dem_sweep's friction_table.yaml: replaces terrain.friction.table"/>
  <arg name="record" default="true" doc="false: write no bag"/>
  <arg name="bag" default="$(optenv PWD /tmp)/hop.bag" doc="bag the simulator writes everything it publishes to (with record:=true; an existing file is overwritten)"/>
  <arg name="rate" default="0" doc="real-time factor of the simulation; 0 = as fast as possible"/>
  <arg name="rviz" default="false" doc="true: start rviz with rviz/hop.rviz (robot or plate, foot wrench, grains by v_norm, added mass; needs Debian's rviz)"/>
  <arg name="max_trials" default="$(eval 0 if str(arg('rviz')).lower() == 'true' else 1)" doc="trials before the simulator exits; 0 = keep serving kick-off commands (the default with rviz:=true, so the view stays until Ctrl-C)"/>
  <arg name="controller" default="true" doc="start kickoff_controller; false to connect your own on /kickoff"/>
  <arg name="delay" default="0" doc="sim time kickoff_controller waits after the simulator subscribes [s]"/>
  <arg name="lockstep" default="false" doc="robot: wait for a /hopper/leg_command every control period"/>
  <arg name="control_period" default="0.001" doc="robot: period of /hopper/state and of the leg commands [s]"/>
  <arg name="command_timeout" default="1.0" doc="robot, lockstep: wall time to wait for a command before holding the last [s]"/>
  <arg name="world_frame" default="world" doc="fixed frame of the simulation (REP 105), parent of every tf it publishes"/>
  <arg name="plate_frame" default="plate" doc="plate: frame of the plate's bottom-face centre"/>
  <arg name="tf_prefix" default="none" doc="robot: none, or a prefix of its link frames (rover1: rover1/base_link, ...; several robots)"/>

  <param name="use_sim_time" value="true"/>
  <param if="$(arg robot)" name="robot_description" textfile="$(arg urdf)"/>
  <!-- The plate, so that rviz's RobotModel draws it on the plate frame the simulator publishes. -->
  <param unless="$(arg robot)" name="robot_description" textfile="$(find granular_hopper)/urdf/plate.urdf"/>

  <node pkg="granular_hopper" type="terrain_sim_node" name="terrain_sim" output="screen" required="true" clear_params="true">
    <rosparam command="load" file="$(arg config)" ns="config"/>
    <param if="$(eval arg('friction') not in ('', 'config'))" name="config/terrain/friction/mode" value="$(arg friction)"/>
    <rosparam if="$(eval arg('friction_table') not in ('', 'none'))" command="load" file="$(arg friction_table)" ns="config/terrain/friction/table"/>
    <param name="bag" value="$(eval arg('bag') if str(arg('record')).lower() == 'true' else '')"/>
    <!-- A normal end shuts the launch down as Ctrl-C would (no "REQUIRED process has died" alarm). -->
    <param name="end_launch" value="true"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="max_trials" value="$(arg max_trials)"/>
    <param name="world_frame" value="$(arg world_frame)"/>
    <!-- Each mode refuses the other's parameters (a typo must not pass silently), hence the if/unless. -->
    <param unless="$(arg robot)" name="plate_frame" value="$(arg plate_frame)"/>
    <param name="particles_rate" value="$(arg particles_rate)"/>
    <param if="$(arg robot)" name="config/robot/urdf" value="$(arg urdf)"/>
    <param if="$(arg robot)" name="lockstep" value="$(arg lockstep)"/>
    <param if="$(arg robot)" name="control_period" value="$(arg control_period)"/>
    <param if="$(arg robot)" name="command_timeout" value="$(arg command_timeout)"/>
    <param if="$(arg robot)" name="tf_prefix" value="$(eval '' if arg('tf_prefix') == 'none' else arg('tf_prefix'))"/>
  </node>

  <node if="$(arg controller)" pkg="granular_hopper" type="kickoff_controller_node" name="kickoff_controller" output="screen" clear_params="true" required="true">
    <param name="angle_deg" value="$(arg angle_deg)"/>
    <param name="f_max" value="$(arg f_max)"/>
    <param name="t_end" value="$(arg t_end)"/>
    <param name="drive" value="$(arg drive)"/>
    <param name="delay" value="$(arg delay)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find granular_hopper)/rviz/hop.rviz"/>
</launch>
