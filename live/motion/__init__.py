"""Segments -> a motion plan: parameters and presets, keyframes, the right hand's
Bezier chains, speed profiles, reach, the other body parts, and timelines."""
