# @package _global_
# Fig. 7: bend and twist energies of a rotating monostate flagellum over pitch x radius:
# the runs of Fig. 4b, read for their energies (mean over the second half).
defaults:
  - fig4b
