<!-- The paper's Table III beside ours (fixed vs variable friction, and with dem:= the robot on the DEM bed), the
     kick-off angle search and its trade-off figure: runs `robot_table3` (no simulator node needed). Writes
     table3.csv, stance.csv, search.csv and tradeoff.png to out. -->
<launch>
  <arg name="out" default="$(optenv PWD /tmp)/table3" doc="output directory"/>
  <arg name="angle_deg" default="60" doc="kick-off angle of the Table III rows, (0, 90] deg"/>
  <arg name="config" default="$(find granular_hopper)/config/robot_rom.yaml" doc="robot scenario"/>
  <arg name="dem_sweep" default="none" doc="none, or a dem_sweep's sweep.csv: take the variable-friction table from it"/>
  <arg name="friction_table" default="none" doc="none, or a mu(theta) file (a dem_sweep's friction_table.yaml) for the variable-friction row"/>
  <arg name="dem" default="none" doc="none, or a robot config with backend: dem (config/robot_dem.yaml): adds the DEM row (minutes)"/>
  <arg name="search" default="true" doc="false: only Table III, no angle search"/>
  <arg name="plots" default="true" doc="false: CSV only"/>
  <node pkg="granular_hopper" type="robot_table3" name="robot_table3" output="screen" required="true"
        args="$(eval '--out ' + arg('out') + ' --angle ' + str(arg('angle_deg')) + ' --config ' + arg('config') + ((' --dem-sweep ' + arg('dem_sweep')) if arg('dem_sweep') not in ('', 'none') else '') + ((' --friction-table ' + arg('friction_table')) if arg('friction_table') not in ('', 'none') else '') + ((' --dem ' + arg('dem')) if arg('dem') not in ('', 'none') else '') + ('' if str(arg('search')).lower() == 'true' else ' --no-search') + ('' if str(arg('plots')).lower() == 'true' else ' --no-plots'))"/>
</launch>
