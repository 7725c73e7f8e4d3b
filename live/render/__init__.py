"""Offline output of a whole song: frames, BVH, the trajectory plot, video."""
