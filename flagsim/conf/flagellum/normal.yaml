# Table II flagellum: 9 um normal filament, 60 nm hook with a/20 bending.
filament:
  form: normal
  length: 9.0  # um
hook:
  length: 0.06  # um
  bend_ratio: 0.05
