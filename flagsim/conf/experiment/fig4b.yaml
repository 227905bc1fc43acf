# @package _global_
# Fig. 4b: steady flux of one rotating monostate flagellum over helical pitch x radius
# (L = 9 um, eps = 3.5 ds).  The swept form is defined here and used as the rest form.
t_end: 0.1
output:
  every: 1.0e-3
polymorph:
  forms:
    swept: {pitch: 2.1611, radius: 0.2161, handedness: -1}
flagellum:
  filament:
    form: swept
hydra:
  sweeper:
    params:
      polymorph.forms.swept.pitch: 1.0,1.5,2.0,2.5,3.0
      polymorph.forms.swept.radius: 0.1,0.2,0.3,0.4
