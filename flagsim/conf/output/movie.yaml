# Frames for a smooth movie (flagsim-movie): every 0.5 ms, with triads.
every: 5.0e-4  # s
flush_every: 20
triads: true
