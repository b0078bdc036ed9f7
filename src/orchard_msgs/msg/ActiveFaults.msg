# Faults the simulator injects right now (ground truth for evaluation).
std_msgs/Header header
string[] sensors           # one entry per active fault, same order as types
string[] types
