# Forward Euler, as in the paper; the step comes from the resolution preset.
integrator: euler
max_strain: 1.0
allow_unstable: false
