# A frame every 0.1 ms of simulated time, written in batches of 10.
every: 1.0e-4  # s
flush_every: 10
triads: false
