# @package _global_
# A peritrichous cell: a spherocylinder 2.5 um long and 0.9 um wide with 4 normal
# flagella over its side (motors on a helix over the middle 60 % of the length, axes 45 deg
# from the normal toward the rear pole), free.  All four run CCW at 100 Hz and bundle behind
# the body; from t = 0.5 s flagellum 0 (the rearmost) goes through the polymorphic cycle as
# Fig. 12's flagellum 1 does, its motor CW from 0.5 to 0.7 s (motor.follow_polymorph): it
# leaves the bundle and the cell tumbles, then it rejoins.
scene:
  layout: body
  n: 4
body:
  shape: spherocylinder
  length: 2.5
  width: 0.9
  free: true
polymorph:
  start: 0.5
  interval: 0.1
  sequence: [semicoiled, curly1, normal]
  flagella: [0]
t_end: 1.0
output:
  every: 5.0e-3
