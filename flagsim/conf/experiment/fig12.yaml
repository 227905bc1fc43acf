# @package _global_
# Figs. 12 and 14 (left): three flagella around a central one bundle; flagellum 1 (index 0)
# goes through the cycle from t = 0.7 s (semicoiled), 0.8 s (curly 1), 0.9 s (normal).
defaults:
  - override /scene: central
  - override /polymorph: cycle
# the motors' reactions on a cell body of radius 1 um behind them, not at each motor node:
# it reproduces more of Figs. 9-13 than the paper's point motor does (docs/modelling.md,
# "Motor"); motor.body_radius=0 is the point motor
motor:
  body_radius: 1.0
t_end: 1.2
output:
  every: 5.0e-3
polymorph:
  start: 0.7
  flagella: [0]
