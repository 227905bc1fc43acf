# @package _global_
# Figs. 8-9: 1 to 4 normal flagella (CCW, 100 Hz) with motors on the 0.8644 um ring bundle;
# flux over time for each number of flagella, snapshots at t = 1 s.
defaults:
  - override /scene: ring
t_end: 1.0
output:
  every: 5.0e-3
scene:
  n: 4
tracers:
  count: 40
hydra:
  sweeper:
    params:
      scene.n: 1,2,3,4
