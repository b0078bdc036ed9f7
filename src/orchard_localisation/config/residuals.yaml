# Residual generators of the localisation (SPEC.md section 3), read by
# orchard_localisation::ResidualModel (include/orchard_localisation/residuals.hpp) and used by
# the Localiser. Every residual names its constraint set of config/tractor_model.yaml
# (Table 1); at load the set is checked to be structurally overdetermined with every
# constraint in its over-determined part, and to exist in each semantic state listed.
# `kind: sequential` residuals are computed by the generic generator from the equations of
# their set (include/orchard_localisation/residual_generator.hpp; each constraint names its
# equation in tractor_model.yaml); the set must be an MSO set (one more constraint than
# unknowns) with a plan under integral causality. The others are observer residuals: the
# EKF's innovations and the row association are their generators.
# The fault signature matrix (sensor faults x residuals) is derived, never written: a sensor
# of a residual's set is in its signature iff its design fault (signature_design below)
# moves the tested quantity by the test's detectable amount at one of the design drives,
# computed by running the set's generator plan on that drive with and without the fault
# (observer residuals: over one update interval). Sensors that cannot be evaluated (the
# laser's constraints have no equation) stay in (structural). With the shipped files:
#                        gps  gyro  encoder  steering  laser_rows
#   gps_innovation        1    .      .        .         .
#   turn_gyro_steering    .    1      .        1         .
#   turn_gyro_wheels      .    1      .        .         .
#   speed_encoder_gps     1    .      1        .         .
#   lateral_gps_laser     1    .      .        .         1      (rows only)
#   along_gps_laser       1    .      .        .         1      (rows only)
#   row_innovation        .    1      1        1         1      (rows only, structural)
# (scripts/structural_analysis --residuals prints the responses and the fault modes.)
# Isolation: the single sensor one of whose fault modes (below) covers the alarms and leaves
# the fewest of its active residuals silent, then the earlier mode; an ambiguous pattern is
# held `confirm_time` before it is acted on.
#
# Noise normalisation: z = r / sqrt(sigma^2 + (sigma_rel m)^2 + (sigma_steer |theta| m)^2 +
# (gps_factor sigma_gps)^2), m = magnitude of the compared signal. Figures from the
# simulator's sensor models (include/orchard_sim/sensors.hpp, tractor.hpp): gyro white
# noise 0.002 rad/s at 100 Hz, steering 0.003 rad at 50 Hz, 2048 counts/rev on 0.42 m wheels
# (1.29 mm), RTK fixed 0.02 m / float 0.25 m with a 20 s Gauss-Markov error, slip 1 % +
# 8 %/rad of steering, lateral slip 10 %/rad.
# Tests: thresholds from the target mean time between false alarms (s) and the sample rate.
sensors: [gps, gyro, encoder, steering, laser_rows]
model_sensors: {laser: laser_rows, encoder: encoder, steering: steering, gps: gps, gyro: gyro}
# confirm_time: longer than the slowest residual of a shared signature takes to alarm
# (turn_gyro_wheels: 0.5 s windows), so that a gyro fault is not taken for steering.
isolation: {confirm_time: 1.2}
# Data checks (s): no fix (or quality 0) / no message for this long is a fault of that
# sensor; laser_rows: no valid return at all in a row state while the map puts trees in
# the laser's fan (blackout).
data_timeouts: {gps: 0.5, gyro: 0.2, encoder: 0.2, steering: 0.2, laser_rows: 0.25}
# What the signatures are derived for: the smallest faults per sensor the diagnosis is
# required to find (the fault suite's lower bounds: a 0.3 m GPS step, a 1 cm/s GPS ramp, a
# 2 % encoder scale error, 0.005 rad/s (0.3 deg/s) of gyro bias, a 0.02 rad (1.1 deg)
# steering offset) and the drives it must find them in (a row at working speed, a headland
# turn). gps_sigma: the fixes' sigma at design, RTK fixed (receiver specification 1-2 cm).
# A sensor may fail in several modes (a list, in the order of preference): each mode, and
# for a position each direction (along and across the motion), moves its own residuals --
# a ramp grows too slowly for the innovation and the 5 s displacement to see it across the
# motion, a step does not. The isolation scores a sensor by its best-explaining mode; on
# equal evidence the earlier mode is preferred (an encoder scale error before a GPS ramp
# along the motion, which the structure cannot tell apart at constant speed).
signature_design:
  gps_sigma: 0.02
  faults:
    gps: [{offset: 0.3}, {ramp: 0.01}]
    gyro: {offset: 0.005}
    encoder: {scale: 0.02}
    steering: {offset: 0.02}
  drives:
    - {name: row, speed: 1.5, steering: 0.0}
    - {name: headland_turn, speed: 1.0, steering: 0.35}
residuals:
  - name: gps_innovation
    description: "GPS vs dead reckoning: NIS of the EKF's GPS innovation, before fusing it"
    kind: gps_innovation
    constraints: [m1, m2, m3, m4, c1, c2, c4, c5]
    # The innovation's sigma at design (RTK fixed): the test itself uses the EKF's S.
    normalisation: {sigma: 0.02}
    semantic_states: [open_field, headland, dense_trees, sparse_trees, end_of_row]
    rate: 10
    test: {type: chi_square, dof: 2, change: 100, single_sample: true,
           false_alarm_interval: 3.6e5, hysteresis: 0.3, hold: 1.0, cap: 2}
  - name: turn_gyro_steering
    description: "gyro turn rate (EKF bias removed) vs the steering model v tan(theta) / L"
    kind: sequential
    constraints: [m1, m2, m4, c3]
    residual_equation: m4
    semantic_states: [open_field, headland, dense_trees, sparse_trees, end_of_row]
    rate: 10
    window: 0.1
    min_speed: 0.0
    normalisation: {sigma: 0.003, sigma_rel: 0.03, sigma_steer: 0.25}
    test: {type: cusum, change: 3.0, false_alarm_interval: 3.6e5, hysteresis: 0.3, hold: 1.0, cap: 2}
  - name: turn_gyro_wheels
    description: "gyro turn rate vs the rear wheels' difference turn rate (c7)"
    kind: sequential
    constraints: [m1, m4, c7]
    residual_equation: m4
    semantic_states: [open_field, headland, dense_trees, sparse_trees, end_of_row]
    rate: 2
    window: 0.5
    # At any speed, standstill included: a tractor does not turn on the spot, so the wheel
    # difference is then exactly 0 and a gyro bias is all the residual shows (the 0.5 s
    # windows average the encoder quantisation, 1.29 mm, to 0.8 mrad/s at walking pace).
    min_speed: 0.0
    normalisation: {sigma: 0.002, sigma_rel: 0.03, sigma_steer: 0.25}
    test: {type: cusum, change: 3.0, false_alarm_interval: 3.6e5, hysteresis: 0.3, hold: 1.0, cap: 2}
  - name: speed_encoder_gps
    description: "GPS antenna displacement vs the dead-reckoned one (encoders, steering model) over 5 s, along the motion"
    kind: sequential
    constraints: [m1, m2, m3, c1, c2, c3, c4, c5]
    residual_equation: m3
    component: along_motion
    semantic_states: [open_field, headland, dense_trees, sparse_trees, end_of_row]
    # 5 s windows: the GPS error is a 20 s Gauss-Markov process, its change over T grows as
    # sqrt(2 (1 - exp(-T/20))) sigma (0.66 sigma at 5 s) while a scale fault grows as T
    # (5 % of 7.5 m = 0.375 m vs 0.17 m under RTK float).
    rate: 0.2
    window: 5.0
    min_speed: 0.5
    normalisation: {sigma: 0.01, sigma_rel: 0.006, sigma_steer: 0.1, gps_factor: 0.7}
    test: {type: cusum, change: 2.0, false_alarm_interval: 3.6e5, hysteresis: 0.3, hold: 0.0, cap: 1.2}
  - name: lateral_gps_laser
    description: "GPS cross-row offset (lever arm removed) vs the laser row offset, same mapped row"
    kind: lateral_gps_laser
    constraints: [m3, m5, m7, c6]
    semantic_states: [dense_trees, sparse_trees]
    rate: 10
    normalisation: {sigma: 0.03, gps_factor: 1.5}
    test: {type: cusum, change: 4.0, false_alarm_interval: 3.6e5, hysteresis: 0.3, hold: 1.0, cap: 2}
  - name: along_gps_laser
    description: "GPS along-row position (lever arm removed) vs the trees seen whole (their bearings from the laser to the mapped trees, rays met with the row lines), same mapped rows"
    kind: along_gps_laser
    # m6 (the trees' bearings) needs the row lines' offset and heading (m5, m7) to place the
    # rays: a set of redundancy 2, all of it in the over-determined part.
    constraints: [m3, m5, m6, m7, c6]
    semantic_states: [dense_trees, sparse_trees]
    rate: 10
    # As lateral_gps_laser: the GPS part scaled by gps_factor; the trees' part is the mean's
    # own variance (edge quantisation and tree_position_sigma, projected on the row).
    normalisation: {sigma: 0.03, gps_factor: 1.5}
    test: {type: cusum, change: 4.0, false_alarm_interval: 3.6e5, hysteresis: 0.3, hold: 1.0, cap: 2}
  - name: row_innovation
    description: "laser row-line innovation (offset, heading) vs the map prediction, before fusing it"
    kind: row_innovation
    constraints: [m1, m2, m4, m5, m7, c1, c2, c4, c5, c6]
    # Not at the row ends: the fitted lines of the last trees are short and biased there.
    semantic_states: [dense_trees, sparse_trees]
    rate: 37.5
    # No per-sample threshold: a single odd line fit (a lane 7.5 m wide near its end) is
    # not a fault; two consecutive NIS ~ 20 (lambda = 100 design) are.
    test: {type: chi_square, dof: 2, change: 100, single_sample: false,
           false_alarm_interval: 3.6e5, hysteresis: 0.3, hold: 1.0, cap: 2}
