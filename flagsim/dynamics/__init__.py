"""The right-hand side (state -> velocities) and the time steppers."""
