# Any placement: one entry per flagellum with its motor position (um) and axis; each entry
# may also set form, filament_length, hook_length, hook_bend_ratio, rate.
layout: list
flagella:
  - {position: [-0.6, 0.0, 0.0], axis: [0.0, 0.0, 1.0]}
  - {position: [0.6, 0.0, 0.0], axis: [0.0, 0.0, 1.0], hook_bend_ratio: 0.025}
