# Cumulative quadrature encoder counts of the rear wheels (they wrap as int64 never will).
std_msgs/Header header
int64 left                 # counts since the driver started, forward positive
int64 right
