# @package _global_
# Coarse and fast: ds = 0.1 um (92 points for 9.06 um), eps = 2.5 ds = 0.25 um, dt = 1e-6 s.
# About 5x cheaper per step and 10x fewer steps than `paper`; the blob (the filament's
# effective thickness) is 2.4x the paper's and a 60 nm hook is one 0.1 um segment.
# Why not the paper's eps = 3.5 ds here: that blob (0.35 um) is wider than the normal
# helix's radius (0.216 um); at ds = 0.1 a single flagellum then tilts over within 0.1 s and
# its flux collapses, while eps = 0.25 um gives within 3 % the flux of ds = 0.07 at that eps
# (docs/modelling.md, "Known limitations").
discretization:
  ds: 0.1
  eps_over_ds: 2.5
solver:
  dt: 1.0e-6
