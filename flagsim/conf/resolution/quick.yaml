# @package _global_
# A faithful preview: the paper's blob (eps = 0.105 um, the filament's thickness) on a
# coarser filament, ds = 0.06 um (152 points for 9.06 um; the 60 nm hook is one segment),
# single-precision flow sums and implicit steps of 1e-5 s.  Against the paper's forward
# Euler (docs/accuracy.md): four flagella apart, tips within 0.006 um and the flux within
# 1 %; through a motor reversal the flux is 10 % off.  The blob is kept because it sets the
# physics: a blob wider than the helix's radius (0.216 um) changes the flow.
# solver=euler works here too (its limit is set by eps, not ds).
discretization:
  ds: 0.06
  eps: 0.105
solver:
  dt: 1.0e-5
  precision: float32
