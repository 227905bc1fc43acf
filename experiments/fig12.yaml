# @package _global_
# Figs. 12 and 14 (left): three flagella around a central one bundle; flagellum 1 (index 0)
# goes through the cycle from t = 0.7 s (semicoiled), 0.8 s (curly 1), 0.9 s (normal).
defaults:
  - override /scene: central
  - override /polymorph: cycle
t_end: 1.2
output:
  every: 5.0e-3
polymorph:
  start: 0.7
  flagella: [0]
