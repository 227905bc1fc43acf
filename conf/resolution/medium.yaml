# @package _global_
# The paper's physics on a coarser filament: the paper's blob (eps = 0.105 um) and hook (two
# segments of 0.03 um), the filament at ds = 0.045 um (200 segments for 9 um), the default
# implicit stepper at 5e-6 s, single-precision flow sums.  Against the paper's spacing
# (docs/accuracy.md, "A filament of 0.045 um"): four flagella on the ring, 40 ms apart,
# tips within 0.002 um and the flux within 0.65 % (issue 9's bars), and Fig. 8's bundle
# forms alike (complete 0.545 s against 0.555 s) and, averaged over time (flux_mean), pumps
# what it does to 2.6 % at the default step (its frames' 28 % less was the frames'
# stroboscope and, before session 26, the paper spacing's contact bursts); but
# through Fig. 5's reversal the semicoiled and curly forms pump 11 % more backwards.  So:
# for flagella that bundle without polymorphic transformations, not for reversals.
discretization:
  ds: 0.045
  eps: 0.105
  hook_ds: 0.03
solver:
  dt: 5.0e-6
  precision: float32
