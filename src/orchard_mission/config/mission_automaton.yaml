# The mission supervisor's automaton (orchard_mission::MissionAutomaton,
# include/orchard_mission/mission_automaton.hpp). Each tick the first transition that applies
# gives the mode (MissionState.mode), the command for the drive control (continue, avoid,
# halt, stop) and the path status (direct, avoidance, none).
#   from: the modes it applies in (default: any)
#   if:   conditions that must all hold; `!name` must not hold. The conditions:
#     finished         the mission's last task is done
#     stop_rule        the rules say stop (mission_rules.yaml: localisation lost, unknown mode)
#     paused           operator pause
#     operator_needed  a stall whose alternatives (mission_rules.yaml `stall:`) are used up
#     stall_wait       a stall being waited out with the engine at idle
#     stall_replan     a stall: a fresh plan around what blocks is tried
#     obstacle         an obstacle on the path within the look-ahead, or a mover about to cross
#     on_path          a (static) obstacle on the path
#     mover            a moving obstacle's predicted track meets the footprint
#     obstacle_recent  an obstacle within the last clear_time (1 s)
#     avoid_allowed    the rule tables allow avoidance manoeuvres here
#     avoidance_found  the planner has an avoidance path
#     on_avoidance_path  following an avoidance path
#   idle: engine at reduced rpm while in it (otherwise the tables' reduced_rpm when stopped)
# Validated at load: unknown names are errors; the last transition is unconditional; avoid
# needs avoid_allowed and avoidance_found; finished, stop_rule, operator_needed and paused are
# decided (alone, stopping or halting) before any transition that moves, and `if: [obstacle]`
# halts before any that continues.
initial: running
transitions:
  - {if: [finished], mode: finished, command: stop, path: none}
  - {if: [stop_rule], mode: stopped, command: stop, path: none}
  - {if: [operator_needed], mode: stalled, command: stop, path: none}
  - {if: [paused], mode: paused, command: halt, path: none}
  # A static obstacle where the tables allow avoiding and the planner found a way round: avoid
  # (never round a mover: its avoidance path is void by the time it is driven).
  - {if: [on_path, "!mover", avoid_allowed, avoidance_found], mode: avoiding, command: avoid, path: avoidance}
  # A stall: the fresh plan round what blocks, where avoiding is allowed.
  - {if: [stall_replan, "!mover", avoid_allowed, avoidance_found], mode: avoiding, command: avoid, path: avoidance}
  - {if: [stall_wait], mode: waiting, command: halt, path: none, idle: true}
  # Any other obstacle (dense trees, no avoidance path, a mover): halt until it has been gone
  # for clear_time.
  - {if: [obstacle], mode: halted, command: halt, path: none}
  - {from: [halted, waiting], if: [obstacle_recent], mode: halted, command: halt, path: none}
  - {if: [on_avoidance_path, avoid_allowed], mode: avoiding, command: continue, path: avoidance}
  # Avoidance no longer allowed here (the route rejoins the path inside the rows, localisation
  # degraded): no new manoeuvre, and with nothing in the way (obstacles halted above) the
  # planned, collision-checked route back onto the mission path is driven at this state's speed
  # -- halting on it would wait for ever.
  - {if: [on_avoidance_path, "!obstacle"], mode: running, command: continue, path: avoidance}
  - {mode: running, command: continue, path: direct}
