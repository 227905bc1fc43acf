# n flagella with their motors evenly on a circle, axes +z (Figs. 8-9: n = 1..4, 0.8644 um).
layout: ring
n: 4
radius: 0.8644  # um
