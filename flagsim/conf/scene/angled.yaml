# Two flagella whose axes make an angle 2 phi, splayed apart for phi > 0 (Fig. 11).
layout: angled
separation: 1.2  # um
half_angle: 10.0  # phi, degrees
