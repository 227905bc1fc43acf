"""The time loop and its callbacks (diagnostics, blow-up guard, progress)."""
