# Two parallel flagella, motors `separation` apart on x (Fig. 10).
layout: parallel
separation: 1.2  # um
