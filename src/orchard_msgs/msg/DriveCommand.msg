# Command to the real-time drive control for the next 0.5-1 m of travel.
std_msgs/Header header
float64 speed              # m/s along base_link x, >= 0 when a trailer is hitched
float64 steering_angle     # rad, front wheels (bicycle model), positive turns left
bool reduced_engine_rpm    # the supervisor paused the tractor and asks for idle RPM
