# Linearly implicit Euler with the mobility's blocks of 16 nodes implicit (the default; the
# step comes from the resolution preset).  flagsim.dynamics.implicit, docs/stability.md.
integrator: implicit
block: 16
refresh: 50
max_strain: 1.0
allow_unstable: false
