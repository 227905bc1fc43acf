# @package _global_
# Figs. 5-6: one flagellum through the cycle normal -> semicoiled (t = 0.05 s) -> curly 1
# (0.15 s) -> normal (0.25 s), kinks at 90 um/s, motor CW from 0.05 to 0.25 s; snapshots,
# torsion map, flux and energies over time, with tracers.
defaults:
  - override /polymorph: cycle
t_end: 0.4
output:
  every: 1.0e-3
tracers:
  count: 60
