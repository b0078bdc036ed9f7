# Perception indicators of one frame (SPEC.md section 4) and their quantisation.
std_msgs/Header header
string[] names             # e.g. y_gp, y_fs, y_ls, y_o, y_re
float64[] values           # same order
uint8[] levels             # quantised level of each indicator (the model's quantisers)
uint32 symbol              # the automaton's output symbol w
uint8 motion               # the automaton's input symbol v
float32 compute_time       # s, indicators of this frame
