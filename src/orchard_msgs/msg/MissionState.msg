# State of the mission execution supervisor (SPEC.md section 5).
# obstacle_behaviour: none (no obstacle handling needed), avoid (avoidance manoeuvres
# allowed), halt (stop and wait until the obstacle is gone). A string constant takes the rest
# of its line, so the comments stand above.
string OBSTACLE_NONE=none
string OBSTACLE_AVOID=avoid
string OBSTACLE_HALT=halt
string PATH_DIRECT=direct
string PATH_AVOIDANCE=avoidance
string PATH_NONE=none
std_msgs/Header header
string task                        # current task of the mission, e.g. "row r03" or "turn r03->r05"
uint32 task_index                  # index into the mission's task list
uint8 semantic_state               # SemanticState constant the supervisor used
string mode                        # name of the mission supervisor automaton state
string[] allowed_services          # e.g. drive, spray, avoid
float32 max_speed                  # m/s
string obstacle_behaviour          # OBSTACLE_* above
string path_status                 # PATH_* above
# extension: progress for the operator (appended fields)
uint32 tasks_done                  # tasks completed
uint32 tasks_total
float32 distance_done              # m along the mission path
float32 distance_total             # m, the planned mission path
float32 elapsed                    # s since the mission started
float32 expected_remaining         # s to the end at the last minute's mean progress; -1 unknown
string blocking_reason             # what keeps it from progressing; "" while it progresses
bool stalled                       # no progress for the rules' stall time (mission_rules.yaml stall:)
float32 stalled_for                # s without progress (0 while it progresses)
uint32 stalls                      # stalls so far
