# State of the localisation supervisor automaton (SPEC.md section 3).
# mode before the localiser's first pose (the automaton's modes come after it)
string MODE_INITIALISING=initialising
std_msgs/Header header
string[] sensors           # e.g. gps, gyro, encoder, steering, laser_rows, stereo
bool[] valid               # same order: currently trusted and fused
string mode                # name of the supervisor automaton state
string motion_model        # prediction's motion model (motion_models of the automaton file):
                           # gyro, steering, wheel_difference, gnss_velocity..., none
bool rows_fused            # extension: laser row lines are fused now (laser_rows valid, rows
                           # to see in the semantic state, trusted by the semantic supervisor)
