# @package _global_
# The paper's physics on a coarser filament: the paper's blob (eps = 0.105 um) and hook (two
# segments of 0.03 um), the filament at ds = 0.045 um (200 segments for 9 um), the default
# implicit stepper at 5e-6 s, single-precision flow sums.  Within issue 9's bars against
# the paper's spacing (docs/accuracy.md, "A filament of 0.045 um"): four flagella on the
# ring, 40 ms, tips within 0.002 um and the flux within 0.65 %; through Fig. 5's reversal
# the tip within 0.0073 um, but the flux of the semicoiled and curly forms ~2 um^3/s
# (11 %) more backwards, so runs with polymorphic transformations keep resolution=paper.
discretization:
  ds: 0.045
  eps: 0.105
  hook_ds: 0.03
solver:
  dt: 5.0e-6
  precision: float32
