# @package _global_
# Fig. 4a: steady flux of one normal flagellum (CCW, 100 Hz) over the blob size eps and the
# filament length.  Flux = mean over the second half of the run.
t_end: 0.1
output:
  every: 1.0e-3
discretization:
  eps_over_ds: 3.5
  eps: null  # the swept eps_over_ds sets the blob, whatever the resolution preset says
hydra:
  sweeper:
    params:
      discretization.eps_over_ds: 2.5,3.5,4.5,5.5
      flagellum.filament.length: 7.5,9.0,10.5
