# Test scenario: the default orchard, no faults, no actors; the stack (here the test) drives.
map: ../../../../maps/default_orchard.yaml
duration: 120
seed: 5
season: summer
