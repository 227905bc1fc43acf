# @package _global_
# Fig. 10: two parallel flagella; bundle onset (first meeting) and completion (tips within
# the bundle distance) over hook length x hook bending modulus (a/10 ... a/80).
defaults:
  - override /scene: parallel
# the motors' reactions on a cell body of radius 1 um behind them, not at each motor node:
# it reproduces more of Figs. 9-13 than the paper's point motor does (docs/modelling.md,
# "Motor"); motor.body_radius=0 is the point motor
motor:
  body_radius: 1.0
t_end: 1.0
output:
  every: 5.0e-3
# the steady state: a bundle (every pair of tips within 0.5 um) that has held for 0.1 s,
# ten motor turns; a pair that never bundles runs to t_end
stop:
  bundled_for: 0.1
hydra:
  sweeper:
    params:
      flagellum.hook.length: 0.06,0.12,0.18
      flagellum.hook.bend_ratio: 0.1,0.05,0.025,0.0125
