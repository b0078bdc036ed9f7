# Odometry parameters of the simulated tractor (orchard_sim: TractorParams, OdometryParams),
# read by the odometry nodelet (~calibration_file) and by calibrate_odometry (the nominal
# geometry). scripts/calibrate_odometry writes a file of the same form from a bag with
# RTK-GPS; every field is optional (absent = the default in odometry_model.hpp), unknown
# fields are errors.

# Geometry: rear-axle bicycle model.
wheel_radius: 0.42      # m, rear wheels (nominal)
track_width: 1.3        # m, between the rear wheels (the encoders)
wheelbase: 1.9          # m, rear axle to front axle
counts_per_rev: 2048    # quadrature counts per wheel revolution

# Calibration (m1, m2, m4 of the SPEC).
# encoder_scale = indicated / true distance. The simulated tractor slips 1 % on straight
# stretches (slip_base 0.01: ground speed = wheel speed * 0.99), so its encoders indicate
# 1 / 0.99 = 1.0101 times the ground distance; calibrate_odometry on a fault-free 120 s
# simulator run gives the same to +-0.001.
encoder_scale: 1.0101
steering_offset: 0.0    # rad, measured - true (the simulator's transducer has none)
gyro_bias: 0.001        # rad/s, the simulator's constant gyro bias (plus a random walk of
                        # 1e-4 rad/s/sqrt(s) that no calibration removes)
heading_source: gyro    # gyro | steering | encoders-differential

# Input checks.
gyro_timeout: 0.1       # s: an older gyro sample is stale -> steering model for the step
steering_timeout: 0.1   # s: an older steering sample is stale -> wheel difference
max_wheel_speed: 8.0    # m/s: a count change implying more is rejected (and counted)
max_consecutive_rejects: 5   # then the new counts are the reference (counter restarted)

# Noise model (odometry_model.hpp): per step of distance ds and duration dt
#   var(ds)   = sigma_distance^2 |ds|
#   var(dpsi) = gyro:     sigma_gyro_rate^2 dt + sigma_gyro_bias^2 dt^2
#               steering: (sigma_steering sec^2(theta) ds / L)^2 + sigma_heading_per_m^2 |ds|
#               wheels:   sigma_heading_per_m^2 |ds|
# propagated through the arc step's Jacobians: the pose covariance grows with distance
# and time. The count quantisation (q = 1.29 mm) stays bounded in the pose (cumulative
# counts) and only enters the velocity variances (q^2 / 12 / dt^2 for v).
sigma_distance: 0.02    # m/sqrt(m): slip jitter (simulator: 0.005 per step) and its changes
sigma_gyro_rate: 0.0002  # rad/sqrt(s) (= rad/s/sqrt(Hz)): the gyro's white noise density, its
                         # angle random walk (0.69 deg/sqrt(h)); a gyro whose 100 Hz samples
                         # scatter 2 mrad/s has 0.002 x sqrt(0.01 s). The localiser's EKF
                         # uses the same figure (~gyro_noise_density).
sigma_gyro_bias: 0.001  # rad/s: bias left after calibration (random walk over ~100 s)
sigma_steering: 0.005   # rad: transducer noise 0.003 plus its 0.001 rad quantisation
sigma_heading_per_m: 0.01  # rad/sqrt(m): lateral slip the kinematic models ignore
