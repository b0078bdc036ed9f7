# Localisation supervisor automaton (SPEC.md section 3), read by
# orchard_localisation::SupervisorModel (include/orchard_localisation/supervisor.hpp).
# State: validity kappa_l of each sensor. A sensor is excluded on an isolated H1 event and
# re-included after H0 has held for hold_time seconds. Every sensor is an input of the
# localiser that a residual or data check of config/residuals.yaml can find faulty (checked
# at start-up): a sensor nothing can exclude would be trusted for ever. The stereo camera is
# not an input of the localisation (the semantic level supervises its data).
sensors:
  gps: {hold_time: 5.0}
  gyro: {hold_time: 2.0}
  encoder: {hold_time: 2.0}
  steering: {hold_time: 2.0}
  laser_rows: {hold_time: 3.0}

# Sensors a semantic state makes unavailable (no tree rows to see in headland/open field).
semantic_states:
  open_field: {unavailable: [laser_rows]}
  headland: {unavailable: [laser_rows]}
  dense_trees: {unavailable: []}
  sparse_trees: {unavailable: []}
  end_of_row: {unavailable: []}

# A position can be computed while one of these groups is all usable.
position_sources: [[gps], [encoder, gyro], [encoder, steering], [laser_rows]]

# Motion models of the prediction, in priority order: the first whose sensors are all fused
# in the current mode predicts, and the prediction reads no other sensor (an excluded sensor is
# never an input). Sources: speed encoder | gps (GNSS velocity) | none; turn gyro | steering |
# encoder (wheel difference) | none. `none`: the value is unknown, taken as 0, and the
# covariance grows by the process noise of what it could be (localiser parameters
# unknown_speed_sigma, unknown_turn_rate_sigma). Validated at load: every mode that claims a
# pose has a model with both sources for every validity vector it covers.
motion_models:
  - {name: gyro, speed: encoder, turn: gyro}
  - {name: steering, speed: encoder, turn: steering}
  - {name: wheel_difference, speed: encoder, turn: encoder}
  - {name: gnss_velocity_gyro, speed: gps, turn: gyro}
  - {name: gnss_velocity_steering, speed: gps, turn: steering}
  - {name: gnss_velocity, speed: gps, turn: none}
  - {name: gyro_only, speed: none, turn: gyro}
  - {name: none, speed: none, turn: none}

# Priority order: the first mode whose condition holds on the usable vector (valid and
# available) is the mode. Conditions: all (all usable), none (none usable), any (one of the
# groups all usable). fuse is restricted to the usable sensors.
modes:
  - name: full
    all: [gps, encoder]
    any: [[gyro], [steering]]
    fuse: [gps, gyro, encoder, steering, laser_rows]
    gives: pose
  - name: no_gps
    all: [encoder, laser_rows]
    any: [[gyro], [steering]]
    fuse: [gyro, encoder, steering, laser_rows]
    gives: pose
  - name: dead_reckoning
    all: [encoder]
    any: [[gyro], [steering]]
    fuse: [gyro, encoder, steering]
    gives: pose
  - name: gps_only
    all: [gps]
    fuse: [gps, gyro, encoder, steering, laser_rows]
    gives: position
  - name: position_only
    all: [laser_rows]
    fuse: [laser_rows, gyro]
    gives: position
  - name: lost
    fuse: []
    gives: none
