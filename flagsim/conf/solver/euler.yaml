# The paper's forward Euler (Eqs. 17-18) at 1e-7 s, double precision, below its stability edge at eps =
# 0.105 um (the paper's 1.25e-7 s sits at it; docs/stability.md).
integrator: euler
dt: 1.0e-7
precision: float64
