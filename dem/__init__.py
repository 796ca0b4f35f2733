"""Discrete-element simulation of cohesive plane shear (2D disks, Lees-Edwards, imposed pressure)."""
