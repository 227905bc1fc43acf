scene:
  layout: body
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
  torque: null
  response_time: 0.005
  tether_reaction_on_fluid: true
  body_radius: 0.0
  follow_polymorph: true
  schedule: []
body:
  shape: spherocylinder
  radius: 1.0
  length: 2.5
  width: 0.9
  free: true
  spacing: null
  far_sources: 0
  center:
  - 0.0
  - 0.0
  - 0.0
  axis:
  - 0.0
  - 0.0
  - 1.0
  tilt: 45.0
  span: 0.6
  phase: 0.0
  force:
  - 0.0
  - 0.0
  - 0.0
  torque:
  - 0.0
  - 0.0
  - 0.0
polymorph:
  start: 0.5
  interval: 0.1
  times: null
  sequence:
  - semicoiled
  - curly1
  - normal
  kink_speed: 90.0
  flagella:
  - 0
  forms: {}
contact:
  stiffness: 100.0
  distance: 0.08
tracers:
  count: 0
  radius: 1.5
  height: null
  seed: 0
  points: null
fluid:
  viscosity: 1.0e-06
  drag: 0.008333333333333333
discretization:
  ds: 0.06
  eps_over_ds: 3.5
  eps: 0.105
  hook_ds: null
solver:
  dt: 1.0e-05
  integrator: implicit
  block: 32
  refresh: 50
  merge: 16
  tolerance: 0.0001
  precision: float32
  backend: auto
  max_strain: 1.0
  retries: 2
  allow_unstable: false
  operator:
    reach: 3.0
    max_contact_nodes: 256
    contact_hold: 1.001
    max_stale_turn: 0.5
  implicit:
    first_merge: 4
    max_move: 2.0
    max_turn: 1.0
    max_strain_jump: 0.01
    max_overlap: 0.1
    max_halvings: 10
    wobble: 0.01
    wobble_steps: 8
    creep: 0.02
    creep_floor: 0.02
    hold: 1000
    retry_hold: 30
    turn_segments: false
output:
  every: 0.005
  file: result.h5
  flush_every: 10
  overwrite: false
  triads: false
  flux:
    center: null
    normal: null
    radius: 1.0
    offset: 1.0
    radii: []
    average_every: 0.00025
  progress: false
stop:
  bundled_for: null
  bundle_distance: 0.5
t_end: 1.0
resume: true
branch_from: null
