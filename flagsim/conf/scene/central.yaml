# Three flagella around a central one (flagellum 3, the last; the paper's "flagellum 4"),
# outer axes leaning 15 degrees away from it, tips starting 2.45 um from the central tip
# (Figs. 12-14).
layout: central
tilt: 15.0  # degrees
tip_distance: 2.45  # um
