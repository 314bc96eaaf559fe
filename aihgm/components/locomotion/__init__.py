"""Locomotion for the stability level: footstep planning, LIPM/DCM maths, ZMP preview control, the gait timeline
(swing trajectories), leg and whole-body IK, base state estimation, the sole on the ground (centre of pressure,
sole admittance), the external-impulse observer, and the walking controller that joins them
(:class:`WalkingController`)."""

from aihgm.components.locomotion.com_plan import capture_footstep, dcm, dcm_offset, lipm_step, omega
from aihgm.components.locomotion.estimator import BaseEstimator, BaseState, make_estimator
from aihgm.components.locomotion.footsteps import Foothold, StepLimits, next_footstep, plan_footsteps
from aihgm.components.locomotion.leg_ik import LegIK, RobotKinematics
from aihgm.components.locomotion.params import WalkParams
from aihgm.components.locomotion.walker import JointCommand, WalkingController

__all__ = ["BaseEstimator", "BaseState", "Foothold", "JointCommand", "LegIK", "RobotKinematics", "StepLimits",
           "WalkParams", "WalkingController", "capture_footstep", "make_estimator", "dcm", "dcm_offset", "lipm_step",
           "next_footstep", "omega", "plan_footsteps"]
