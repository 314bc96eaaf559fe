"""Robotics components that live in a level's policy prior (impedance, minimum-jerk MPC, IK, ...)."""
from aihgm.components.min_jerk_mpc import MinimumJerkMPC, Plan  # noqa: F401  (issue 5: the arm level)
