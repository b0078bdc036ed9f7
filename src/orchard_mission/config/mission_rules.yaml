# Mission supervisor rule tables (SPEC.md section 5), read by orchard_mission::Rules
# (include/orchard_mission/rules.hpp). Validated at load: every semantic state x task state
# combination must be given exactly once; unknown names and keys are errors.
#
# table: rows of {semantic, task, max_speed, obstacle, tools, reduced_rpm}
#   semantic: open_field | headland | dense_trees | sparse_trees | end_of_row, a list, or all
#   task:     driving_lane | turning | transit | paused | finished, a list, or all
#   max_speed: m/s, or `treatment` (the mission's tractor.treatment_speed) or `max`
#              (tractor.max_speed); the tractor's max speed is never exceeded
#   obstacle: none | avoid (avoidance manoeuvres allowed) | halt (stop until it is gone)
#   tools:    tool engagement allowed (the tool gate still checks the treatment area)
#   reduced_rpm: engine at reduced rpm while stopped here (halt or pause)
table:
  # Headland and open field: avoidance allowed, higher speed (SPEC.md).
  - {semantic: [open_field, headland], task: [turning, transit], max_speed: 2.5, obstacle: avoid, tools: false, reduced_rpm: false}
  # Lead-in/out of a lane in the headland: no spraying there (a fault to prevent).
  - {semantic: [open_field, headland], task: driving_lane, max_speed: 2.0, obstacle: avoid, tools: false, reduced_rpm: false}
  # Dense trees: never avoid; on an obstacle halt at reduced rpm; speed <= treatment speed.
  - {semantic: dense_trees, task: driving_lane, max_speed: treatment, obstacle: halt, tools: true, reduced_rpm: true}
  - {semantic: dense_trees, task: [turning, transit], max_speed: treatment, obstacle: halt, tools: false, reduced_rpm: true}
  # Sparse trees: gaps in the rows are no room for manoeuvres either; treatment speed.
  - {semantic: sparse_trees, task: driving_lane, max_speed: treatment, obstacle: halt, tools: true, reduced_rpm: true}
  - {semantic: sparse_trees, task: [turning, transit], max_speed: treatment, obstacle: halt, tools: false, reduced_rpm: true}
  # Row ends: still next to the trees; slow, no manoeuvres.
  - {semantic: end_of_row, task: driving_lane, max_speed: treatment, obstacle: halt, tools: true, reduced_rpm: true}
  - {semantic: end_of_row, task: [turning, transit], max_speed: 1.5, obstacle: halt, tools: false, reduced_rpm: true}
  # Paused by the operator / mission finished: stand still at idle.
  - {semantic: all, task: [paused, finished], max_speed: 0.0, obstacle: halt, tools: false, reduced_rpm: true}

# Overlays by the localisation supervisor's mode (orchard_localisation
# config/localisation_supervisor.yaml names): max_speed cap (m/s, treatment, max or none),
# tools (may stay allowed), avoid (avoidance manoeuvres allowed, else halt), stop.
# An unknown mode at run time is treated as `lost`; `lost` must exist and stop.
localisation_modes:
  full:           {max_speed: none, tools: true, avoid: true}
  no_gps:         {max_speed: 2.0, tools: true, avoid: false}    # rows + odometry: fine in rows
  dead_reckoning: {max_speed: 1.0, tools: false, avoid: false}   # drifting pose
  gps_only:       {max_speed: 1.5, tools: true, avoid: true}     # position without heading aid
  position_only:  {max_speed: 0.8, tools: false, avoid: false}   # rows only
  lost:           {max_speed: 0.0, tools: false, avoid: false, stop: true}
  initialising:   {max_speed: 0.0, tools: false, avoid: false, stop: true}  # no pose yet

# Semantic supervisor: what applies while it declares the map and the sensors inconsistent
# (/semantic/state consistent = false; its compatibility table and holds are in
# orchard_semantic config/semantic_supervisor.yaml, the only table): the stricter of both
# states' rows, and this overlay (no tools: map dense trees but sensors headland, no spraying).
semantic_supervisor:
  inconsistent: {max_speed: treatment, tools: false, avoid: false}

# Self-start without an operator pose (orchard_mission self_start.hpp): while the localiser is
# initialising (GNSS position, heading from straight driving), a straight alignment creep at
# `speed` (m/s) for at most `max_distance` (m), only while the laser sees the corridor ahead of
# the footprint (+ side_margin each side) free for the rest of the creep + clear_ahead (m) and
# the semantic state is one of `semantic` (before the pose the observer runs on the wheel
# odometry, map unchecked). Every state by default: a tractor is parked in the yard (open
# field), a headland or at a lane's entrance (end of row); what protects the creep is the
# laser corridor and the distance cap. A farm's rules may leave states out (e.g. open_field
# beside a public road). Remove the block for no self-start.
self_start: {speed: 0.3, max_distance: 8.0, clear_ahead: 3.0, side_margin: 0.3,
             semantic: [open_field, headland, dense_trees, sparse_trees, end_of_row]}

# Passing beside what stands (orchard_mission passing.hpp): an unmapped obstacle that is not
# tracked as moving (a person standing at the tree line, a crate) is passed at the speed whose
# clearance it leaves, c(v) = min_clearance + step_speed * (reaction + v / deceleration): the room
# a person slower than the tracker's moving threshold (step_speed = the nodelet's
# moving_min_speed) covers while the tractor reacts and brakes (its reaction_time and
# deceleration), plus min_clearance (m) for the tracking and localisation error. A pass slower
# than min_speed (m/s) is no pass: closer than c(min_speed) the obstacle is in the way (the
# table's halt or avoid). With the shipped figures: in the way within 0.33 m of the footprint,
# 0.5 m leaves 0.55 m/s, 1 m 1.7 m/s. Remove the block to pass whatever does not touch the
# footprint at the table's speed.
passing: {min_clearance: 0.05, min_speed: 0.15}

# Stalls (orchard_mission stall.hpp): no progress of min_progress (m) along the mission path for
# `timeout` s in a semantic state is a stall, reported on /mission/state (stalled, blocking)
# and /diagnostics (ERROR); then the alternatives in `try` are used in turn, each for
# `timeout` s: replan (a fresh plan round what blocks; only where the table allows avoiding),
# wait_idle (halt with the engine at idle while something blocks), next_task (take the next
# task first and come back at the end: the lane the tractor is heading for is deferred, each
# lane then entered from the end where the tractor is; not between the rows, nor for the last
# lane: then the next alternative at once) and last ask_operator (stop until an operator
# resolves it: /mission/resume). Progress ends a stall. Every state must be given; `try` ends
# with ask_operator. In rows people are waited for (the table halts there) before the lane is
# left for later; in the headland and open field a stall is tried round first.
stall:
  min_progress: 0.5
  states:
    open_field:   {timeout: 20, try: [replan, next_task, wait_idle, ask_operator]}
    headland:     {timeout: 20, try: [replan, next_task, wait_idle, ask_operator]}
    dense_trees:  {timeout: 45, try: [wait_idle, next_task, ask_operator]}
    sparse_trees: {timeout: 45, try: [wait_idle, next_task, ask_operator]}
    end_of_row:   {timeout: 30, try: [wait_idle, next_task, ask_operator]}
