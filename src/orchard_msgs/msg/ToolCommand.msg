# A stamped command to an implement (published beside the plain std_msgs/Bool, e.g.
# /implement/sprayer_command next to /implement/sprayer). The command holds from header.stamp
# until header.stamp + valid_for; a valve controller switches the tool OFF when no newer
# command has arrived by then -- its own dead-man, whatever happens to the supervisor, its
# watchdog or the network. Commands older than the last one applied are ignored.
std_msgs/Header header     # stamp: when the decision was taken (ROS time)
string tool                # "sprayer"
bool on
float32 valid_for          # s, > 0
string reason              # why on or off (the tool gate's first failing condition)
