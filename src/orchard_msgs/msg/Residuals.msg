# Residuals of the fault diagnosis, normalised by their noise, with their tests.
std_msgs/Header header
string[] names
float64[] values
float64[] thresholds
bool[] alarm
