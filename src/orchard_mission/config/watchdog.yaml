# The mission watchdog (orchard_mission/Watchdog, launch/watchdog.launch): it commands stop
# and sprayer off while any lifeline is silent or the estimated pose is outside the geofence.
# Times are ROS time (the simulator's /clock in simulation). Validated at start-up: a broken
# file is an error naming file, field and value, and the watchdog then holds stop.
rate: 50.0                 # Hz: checks, and stop + sprayer off commands while tripped
# s a lifeline may stay unheard after the watchdog starts (the nodes starting); after that a
# never-heard lifeline trips it (a respawned watchdog cannot hear a node that died before)
startup_grace: 5.0
lifelines:                 # a topic (any type) whose silence longer than timeout trips it
  # 20 Hz heartbeat: 3 beats missed; reaction = timeout + one check period <= 0.2 s
  - {name: mission supervisor, topic: mission/heartbeat, timeout: 0.15, mission: true}
  # the localiser's 50 Hz heartbeat: its process (and nodelet manager) alive and its
  # processing thread turning (withheld after ~hang_timeout 0.5 s of wall time without)
  - {name: localiser, topic: localisation/heartbeat, timeout: 0.15}
geofence:
  enabled: true
  margin: 3.0              # m beyond the map's zones (headlands, blocks, mapped roads)
  # the planner keeps every corner of the footprint within this (<= margin): the rest is the
  # room for tracking errors before the watchdog stops the tractor
  plan_margin: 1.5
  pose_topic: localisation/odometry
