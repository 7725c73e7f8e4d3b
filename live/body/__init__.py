"""The body: H-Anim LOA1 rigs, forward kinematics and inverse kinematics."""
