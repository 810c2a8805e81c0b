<!-- One plate kick-off on the simulated terrain, recorded to a bag. Defaults: the paper's 500 N, 0.1 s half
     sine at 60 deg on the reduced-order terrain. The launch ends when the simulator has finished max_trials. -->
<launch>
  <arg name="angle_deg" default="60" doc="drive axis from the horizontal, (0, 90] deg, pushing down and forward"/>
  <arg name="f_max" default="500" doc="peak drive force [N]"/>
  <arg name="t_end" default="0.1" doc="duration of the half sine [s]"/>
  <arg name="backend" default="rom" doc="rom | dem: picks the default config (plate_rom.yaml | dem_quick.yaml)"/>
  <arg name="config" default="$(eval find('granular_hopper') + ('/config/plate_rom.yaml' if arg('backend') == 'rom' else '/config/dem_quick.yaml'))" doc="scenario YAML (backend, plate, terrain or dem, simulation)"/>
  <arg name="particles_rate" default="50" doc="sim-time rate of /terrain/particles (DEM) [Hz]; 0: never"/>
  <arg name="friction" default="" doc="fixed | table: overrides terrain.friction.mode of the config"/>
  <arg name="bag" default="$(optenv PWD /tmp)/hop.bag" doc="bag the simulator writes everything it publishes to; empty: none"/>
  <arg name="rate" default="0" doc="real-time factor of the simulation; 0 = as fast as possible"/>
  <arg name="max_trials" default="1" doc="trials before the simulator exits; 0 = keep serving kick-off commands"/>
  <arg name="controller" default="true" doc="start kickoff_controller; false to connect your own on /kickoff"/>
  <arg name="world_frame" default="world"/>
  <arg name="plate_frame" default="plate"/>

  <param name="use_sim_time" value="true"/>

  <node pkg="granular_hopper" type="terrain_sim_node" name="terrain_sim" output="screen" required="true">
    <rosparam command="load" file="$(arg config)" ns="config"/>
    <param if="$(eval arg('friction') != '')" name="config/terrain/friction/mode" value="$(arg friction)"/>
    <param name="bag" value="$(arg bag)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="max_trials" value="$(arg max_trials)"/>
    <param name="world_frame" value="$(arg world_frame)"/>
    <param name="plate_frame" value="$(arg plate_frame)"/>
    <param name="particles_rate" value="$(arg particles_rate)"/>
  </node>

  <node if="$(arg controller)" pkg="granular_hopper" type="kickoff_controller_node" name="kickoff_controller" output="screen">
    <param name="angle_deg" value="$(arg angle_deg)"/>
    <param name="f_max" value="$(arg f_max)"/>
    <param name="t_end" value="$(arg t_end)"/>
  </node>
</launch>
