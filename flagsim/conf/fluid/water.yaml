# Water (Table II): viscosity and the slip drag of Eq. (17).
viscosity: 1.0e-6  # g/(um s)
drag: 0.008333333333333333  # alpha = 1/120 g/(um s)
