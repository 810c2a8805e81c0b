# The simulator's answer to a /kickoff command, on /kickoff_result: every command gets ACCEPTED or REFUSED when it
# arrives; an accepted one then gets STARTED when its trial begins and FINISHED or FAILED when it ends (or REFUSED,
# if it cannot start, e.g. a kick-off angle at which the robot cannot stand). A controller waits on this topic
# instead of the simulator's log. Match a result to its command by command.header.stamp.
std_msgs/Header header  # stamp: sim time of the answer

uint8 ACCEPTED=0  # queued; queued_ahead trials run before it
uint8 REFUSED=1   # not run: field names the command's field at fault ("" when it is no one field), reason says why
uint8 STARTED=2   # its trial, number trial, begins now
uint8 FINISHED=3  # its trial ended normally; reason holds a one-line summary
uint8 FAILED=4    # its trial stopped early (the simulation became unphysical, or the node was stopped); reason says why
uint8 status

uint32 trial         # the trial's number (1, 2, ...) for STARTED, FINISHED and FAILED; 0 otherwise
uint32 queued_ahead  # ACCEPTED: trials before it (the running one included)
string field         # REFUSED: f_max, t_end, angle, drive, times or forces; "" otherwise
string reason
granular_hopper/KickoffProfile command  # the command answered
