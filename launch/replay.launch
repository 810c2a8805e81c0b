<!-- Re-runs the simulation with the kick-off commands recorded in a bag, at their recorded sim times, and
     writes a new bag. By default with the model recorded in the bag; config:= re-simulates with another one. -->
<launch>
  <arg name="bag" doc="bag written by hop.launch (it holds /kickoff commands and the model's config)"/>
  <arg name="out" default="auto" doc="bag for the re-simulation; auto: BAG.replay.bag"/>
  <arg name="config" default="recorded" doc="recorded (the model in the bag), or a scenario YAML to re-simulate with instead"/>
  <arg name="rate" default="0" doc="real-time factor; 0 = as fast as possible"/>

  <param name="use_sim_time" value="true"/>

  <node pkg="granular_hopper" type="terrain_sim_node" name="terrain_sim" output="screen" required="true" clear_params="true">
    <rosparam if="$(eval arg('config') not in ('', 'recorded'))" command="load" file="$(arg config)" ns="config"/>
    <param name="replay_bag" value="$(arg bag)"/>
    <param name="bag" value="$(eval arg('bag') + '.replay.bag' if arg('out') == 'auto' else arg('out'))"/>
    <param name="end_launch" value="true"/>
    <param name="rate" value="$(arg rate)"/>
  </node>
</launch>
