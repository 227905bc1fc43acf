# @package _global_
# Fig. 11: two flagella whose motor axes make 2 phi; steady tip distance over phi x hook
# bending modulus (hook 60 nm).
defaults:
  - override /scene: angled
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
      scene.half_angle: 5,10,15,20,25,30
      flagellum.hook.bend_ratio: 0.1,0.05,0.025,0.0125
