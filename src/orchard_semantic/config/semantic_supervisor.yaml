# Semantic supervisor (SPEC.md section 4), read by orchard_semantic::SemanticSupervisorConfig
# (include/orchard_semantic/semantic_supervisor.hpp). Compares the observer's state with the
# state of the a-priori map at the estimated pose. THE compatibility table of the stack: the
# mission supervisor acts on the verdict published in /semantic/state (consistent), with these
# holds, and has no table of its own.

# s an incompatible (detected, map) pair must persist before the inconsistency is declared
# (the observer lags a zone change by a few frames at 4-10 Hz; rows are entered at ~1-2 m/s).
inconsistency_hold: 2.0
# s compatible pairs must persist before consistency is declared again.
recovery_hold: 3.0

# Tolerated pairs besides detected == map (SPEC.md section 5: dense trees detected as sparse
# trees keeps spraying allowed; map dense trees but sensors headland is NOT tolerated).
compatible:
  - {detected: sparse_trees, map: dense_trees}
  - {detected: dense_trees, map: sparse_trees}
  # The end-of-row zone is the transition between a row and the headland.
  - {detected: end_of_row, map: dense_trees}
  - {detected: end_of_row, map: sparse_trees}
  - {detected: dense_trees, map: end_of_row}
  - {detected: sparse_trees, map: end_of_row}
  - {detected: end_of_row, map: headland}
  - {detected: headland, map: end_of_row}
  # Headland and open field are both open ground (perceptual aliasing).
  - {detected: headland, map: open_field}
  - {detected: open_field, map: headland}

# Map (and detected) states in which the laser row localiser may feed the fusion (published as
# /semantic/state row_features_trusted, which the localiser obeys).
row_localiser_states: [dense_trees, sparse_trees, end_of_row]
