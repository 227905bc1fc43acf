# The paper's cycle (Fig. 5): normal -> semicoiled at t_ns = start, -> curly 1 at
# start + 0.1 s, -> normal at start + 0.2 s, kinks at 90 um/s; the motor turns CW from
# t_ns to t_cn (motor.follow_polymorph).
start: 0.05  # s
interval: 0.1  # s
sequence: [semicoiled, curly1, normal]
kink_speed: 90.0  # um/s
