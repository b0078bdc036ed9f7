# Measured front-wheel steering angle (bicycle model), REP-103: positive turns left.
std_msgs/Header header
float64 angle              # rad
