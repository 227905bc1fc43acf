# @package _global_
# Coarse and fast: ds = 0.1 um (92 points for 9.06 um), eps = 3.5 ds = 0.35 um, dt = 1e-6 s.
# About 5x cheaper per step and 10x fewer steps than `paper`; the blob (the filament's
# effective thickness) is 3.3x the paper's and a 60 nm hook is one 0.1 um segment.
discretization:
  ds: 0.1
solver:
  dt: 1.0e-6
