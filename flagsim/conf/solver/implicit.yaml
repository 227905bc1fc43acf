# Linearly implicit Euler with the mobility's blocks of 32 nodes implicit (the default; the
# step comes from the resolution preset).  flagsim.dynamics.implicit, docs/stability.md.
integrator: implicit
block: 32
refresh: 50
max_strain: 1.0
allow_unstable: false
