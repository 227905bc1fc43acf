# @package _global_
# A free-swimming cell: one paper flagellum (normal, 9 um, CCW at 100 Hz relative to the
# body) at the rear pole of a sphere of radius 1 um, body and flagellum free of total force
# and torque.  The flagellum trails and pushes the body along +z, which rolls opposite to
# the filament; body_center, body_velocity and body_angular_velocity record it.
scene:
  layout: body
  n: 1
body:
  shape: sphere
  radius: 1.0
  free: true
t_end: 0.1
output:
  every: 1.0e-3
