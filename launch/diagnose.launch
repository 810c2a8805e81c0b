<!-- Sim-vs-real diagnosis (hop_diagnose): where the recordings and the model differ, the physics the model left out,
     the fit with it added. Writes diagnosis.json, report.md and its figures to out. No simulator node is needed.
     roslaunch granular_hopper diagnose.launch bags:="a.bag b.bag" model:=config/plate_rom.yaml out:=/tmp/diag -->
<launch>
  <arg name="bags" doc="recording bags, space-separated, one trial each"/>
  <arg name="model" default="recorded" doc="recorded (the first bag's /granular_hopper/config), or the ROM config the simulation used"/>
  <arg name="out" default="$(optenv PWD /tmp)/diagnosis" doc="output directory"/>
  <arg name="fit" default="all" doc="all (every parameter the model enables), or comma-separated existing parameters to recalibrate"/>
  <arg name="bootstrap" default="20" doc="resamples of the trials for the 95 % intervals"/>
  <arg name="plots" default="true" doc="false: tables and report only"/>
  <node pkg="granular_hopper" type="hop_diagnose" name="hop_diagnose" output="screen" required="true"
        args="$(eval ('--model ' + arg('model') + ' ' if arg('model') not in ('', 'recorded') else '') + '--out ' + arg('out') + ' --bootstrap ' + str(arg('bootstrap')) + ((' --fit ' + arg('fit')) if arg('fit') not in ('', 'all') else '') + ('' if str(arg('plots')).lower() == 'true' else ' --no-plots') + ' ' + arg('bags'))"/>
</launch>
