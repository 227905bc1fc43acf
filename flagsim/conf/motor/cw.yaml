# Clockwise seen from the filament (a tumbling motor), 100 Hz.
rate: -100.0  # Hz
