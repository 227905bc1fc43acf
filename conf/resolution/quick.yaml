# @package _global_
# A faithful preview: the paper's blob (eps = 0.105 um, the filament's thickness) on a
# coarser filament, ds = 0.06 um (152 points for 9.06 um; the 60 nm hook is one segment),
# single-precision flow sums and implicit steps of 1e-5 s.  Its tip and flux errors against
# the paper's physics are in docs/accuracy.md (four flagella, 40 ms: tips within 0.007 um,
# flux within 2.1 %).  The blob is kept because it sets the physics: a blob wider than the
# helix's radius (0.216 um) reverses the four-flagella flux (docs/modelling.md).
# solver=euler works here too (its limit is set by eps, not ds).
discretization:
  ds: 0.06
  eps: 0.105
solver:
  dt: 1.0e-5
  precision: float32
