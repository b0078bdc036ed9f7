# Test scenario (orchard_mission rostest mission_cherry_cleared): the WORLD is
# maps/map_errors/cherry_cleared.yaml -- the default orchard with the north half of cherry rows
# c01 and c02 cleared (last trees at y = 35; the world's treatment area and row-end band end
# with them) -- while the stack is given maps/default_orchard.yaml, whose dense trees and
# treatment area run on to y = 70. Driving lane c01|c02 north the sensors see open ground
# where the map says dense trees: the semantic supervisor must declare the inconsistency, the
# localiser stop fusing row lines and the sprayer stay off until the map is right again (the
# north headland). Winter (bare crowns), another seed than the other rostests.
map: ../../../../maps/map_errors/cherry_cleared.yaml
mission: map_error_lane.yaml
duration: 100
seed: 19
season: winter
start: [65.5, -6.0, 1.5707963]
actors: []
faults: []
