# One flagellum, motor at the origin turning about +z (paper Sec. III A).
layout: single
