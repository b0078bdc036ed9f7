# The simulated sprayer (the implement as a plant, orchard_sim): what was commanded on
# /implement/sprayer_command (or /implement/sprayer), what the valve does (a dead-man: off when no fresh command), and
# whether spraying is allowed at the TRUE pose (inside a treatment area whose tools include
# the sprayer, in a row state of the map): `unsafe` = on where it is not allowed.
std_msgs/Header header
bool commanded             # last /implement/sprayer value
bool on                    # valve open: commanded on and the command younger than the timeout
bool allowed_here          # treatment area with the sprayer and a row label at the true pose
bool unsafe                # on and not allowed_here
uint32 unsafe_events       # onsets of `unsafe` since the start
uint32 rejected_commands   # commands ignored since the start: not from an accepted publisher
