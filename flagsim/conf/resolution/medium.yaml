# @package _global_
# The paper's physics on a coarser filament: the paper's blob (eps = 0.105 um) and hook (two
# segments of 0.03 um), the filament at ds = 0.045 um (200 segments for 9 um), the default
# implicit stepper at 5e-6 s, single-precision flow sums.  Against the paper's spacing
# (docs/accuracy.md): four flagella apart within the accuracy bars (tips 0.002 um, flux
# 0.65 %), and bundles that form and pump alike (Figs. 8-11, docs/results.md); but through
# a motor reversal the semicoiled and curly forms pump 11 % more backwards.  So: for
# flagella that bundle without polymorphic transformations, not for reversals.
discretization:
  ds: 0.045
  eps: 0.105
  hook_ds: 0.03
solver:
  dt: 5.0e-6
  precision: float32
