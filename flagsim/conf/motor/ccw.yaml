# Counterclockwise seen from the filament (a run), 100 Hz.
rate: 100.0  # Hz
