# @package _global_
# Figs. 13 and 14 (right): as Fig. 12, but flagella 1 and 4 (indices 0 and 3, the central
# one) go through the cycle together.
defaults:
  - fig12
polymorph:
  flagella: [0, 3]
