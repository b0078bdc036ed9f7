# Semantic state of the tractor's surroundings (SPEC.md section 4).
uint8 OPEN_FIELD=1
uint8 HEADLAND=2
uint8 DENSE_TREES=3
uint8 SPARSE_TREES=4
uint8 END_OF_ROW=5
std_msgs/Header header
uint8 state                # most probable state
float32[] probabilities    # P(state = i+1), five values
uint8[] possible_states    # states with non-zero probability
uint8 map_state            # state the a-priori map gives at the estimated pose
bool consistent            # estimated state agrees with the map
# Extensions (README "Messages"):
bool input_consistent      # the observer's last frame was consistent with the model (false: it restarted)
bool row_features_trusted  # the semantic supervisor lets the localiser use the laser row features
