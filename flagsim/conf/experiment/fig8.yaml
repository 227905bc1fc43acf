# @package _global_
# Figs. 8-9: 1 to 4 normal flagella (CCW, 100 Hz) with motors on the 0.8644 um ring bundle;
# flux over time for each number of flagella, snapshots at t = 1 s.
defaults:
  - override /scene: ring
# the motors' reactions on a cell body of radius 1 um behind them, not at each motor node:
# it reproduces more of Figs. 9-13 than the paper's point motor does (docs/modelling.md,
# "Motor"); motor.body_radius=0 is the point motor
motor:
  body_radius: 1.0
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
