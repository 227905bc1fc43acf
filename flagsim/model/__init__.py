"""Middle layer: what is simulated (forms, flagella, motors, the packed scene)."""
