scene:
  layout: ring
  'n': 4
  radius: 0.8644
  separation: 1.2
  half_angle: 10.0
  tilt: 15.0
  tip_distance: 2.45
  flagella: []
flagellum:
  filament:
    form: normal
    length: 9.0
    bend: 0.0035
    twist: 0.0035
    shear: 0.8
    stretch: 0.8
    ramp: 2.0
  hook:
    length: 0.06
    bend_ratio: 0.05
    twist_ratio: 1.0
motor:
  rate: 100.0
  tether_reaction_on_fluid: true
  body_radius: 1.0
  follow_polymorph: true
  schedule: []
polymorph:
  start: null
  interval: 0.1
  times: null
  sequence:
  - semicoiled
  - curly1
  - normal
  kink_speed: 90.0
  flagella: null
  forms: {}
contact:
  stiffness: 100.0
  distance: 0.08
tracers:
  count: 40
  radius: 1.5
  height: null
  seed: 0
  points: null
fluid:
  viscosity: 1.0e-06
  drag: 0.008333333333333333
discretization:
  ds: 0.045
  eps_over_ds: 3.5
  eps: 0.105
  hook_ds: 0.03
solver:
  dt: 5.0e-06
  integrator: implicit
  block: 32
  refresh: 50
  merge: 16
  tolerance: 0.0001
  precision: float32
  backend: auto
  max_strain: 1.0
  allow_unstable: false
output:
  every: 0.005
  file: result.h5
  flush_every: 1
  overwrite: false
  triads: false
  flux:
    center: null
    normal: null
    radius: 1.0
    offset: 1.0
    radii:
    - 0.5
    - 2.0
    - 3.0
    - 5.0
  progress: false
stop:
  bundled_for: null
  bundle_distance: 0.5
t_end: 1.0
resume: true
branch_from: null
