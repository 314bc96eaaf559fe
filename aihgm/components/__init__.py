"""Robotics components that live in a level's policy prior (impedance, minimum-jerk MPC, IK, ...)."""
