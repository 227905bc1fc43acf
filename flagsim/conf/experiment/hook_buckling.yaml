# @package _global_
# Hook buckling under the motor's torque (Greenhill), the mechanism behind Fig. 10's corner:
# one flagellum, its motor anchored outside the fluid so the hook carries the filament's
# whole drag torque; hook length x hook bending modulus.  A hook buckles when that torque
# exceeds 2 pi A_hook / L_hook (docs/modelling.md, "Motor").  Under forward Euler the
# anchored motor needs a smaller step (docs/stability.md); the implicit default holds it.
motor:
  tether_reaction_on_fluid: false
t_end: 0.1
output:
  every: 2.0e-3
hydra:
  sweeper:
    params:
      flagellum.hook.length: 0.2,0.4,0.8
      flagellum.hook.bend_ratio: 0.1,0.025,0.0125
