# The tractor's localisation constraint model: Table 1 of Blanke et al. (2012), SPEC.md
# section 3. Read by orchard_localisation::ConstraintModel; analysed by
# scripts/structural_analysis (bipartite graph constraints x unknowns).
# Only the unknowns matter structurally; known variables (measurements, R0, psi0, the map
# M_k) are listed so that every constraint names all it involves.
# differential: true marks an integration (c4, c5); under integral causality it is solved
# only for its first unknown (the integrated state R, psi). solvable_for: [..] would mark
# a non-invertible constraint; the odometry functions are treated as invertible here.
unknowns: [dL, theta, R, psi, u_b, u_g, rho_b, r]
known: [R0, psi0, M_k, n_enc, theta_meas, R_gps, rho_gyro, R_m1, R_m2, psi_m]
sensors: [encoder, steering, gps, gyro, laser]
# orchard_msgs/SemanticState names. Between the rows (dense/sparse trees, end of row) the
# laser sees tree rows; in the headland and the open field it does not (m5-m7 drop out).
semantic_states: [open_field, headland, dense_trees, sparse_trees, end_of_row]
constraints:
  - {name: c1, variables: [u_b, dL, theta], equation: odometry_translation, description: "u_b = f_odo,tran(dL, theta)"}
  - {name: c2, variables: [u_g, u_b, psi], equation: body_to_ground, description: "u_g = A_gb(psi) u_b"}
  - {name: c3, variables: [rho_b, dL, theta], equation: odometry_rotation_steering, description: "rho_b = f_odo,rot(dL, theta)"}
  - {name: c4, variables: [R, u_g, R0], differential: true, equation: integrate_position, description: "R = int u_g dt + R0"}
  - {name: c5, variables: [psi, rho_b, psi0], differential: true, equation: integrate_heading,
     description: "psi = int rho_b dt + psi0"}
  - {name: c6, variables: [r, R, psi, M_k], description: "r = g3(R, psi, M_k)"}
  # Not in Table 1: the rear wheels' differential kinematics, a second relation between the
  # wheel distances and the turn rate that does not need the steering angle.
  - {name: c7, variables: [rho_b, dL], equation: odometry_rotation_wheels, extension: true,
     description: "rho_b = (dL_right - dL_left) / (track dt)"}
  - {name: m1, variables: [n_enc, dL], sensor: encoder, equation: encoder_counts, description: "n_enc = dL / gamma"}
  - {name: m2, variables: [theta_meas, theta], sensor: steering, equation: steering_sensor,
     description: "theta_meas = theta"}
  - {name: m3, variables: [R_gps, R], sensor: gps, equation: gnss_antenna, description: "R_gps = R"}
  - {name: m4, variables: [rho_gyro, rho_b], sensor: gyro, equation: gyro_rate, description: "rho_gyro = rho_b"}
  - {name: m5, variables: [R_m1, r, R, psi, M_k], sensor: laser, dropped_in: [open_field, headland],
     description: "R_m1 = L1(r, R, psi, M_k): lateral offset to the rows"}
  - {name: m6, variables: [R_m2, r, R, psi, M_k], sensor: laser, dropped_in: [open_field, headland],
     description: "R_m2 = L2(r, R, psi, M_k): along-row position / row end"}
  - {name: m7, variables: [psi_m, r, R, psi, M_k], sensor: laser, dropped_in: [open_field, headland],
     description: "psi_m = L3(r, R, psi, M_k): heading from the row lines"}
