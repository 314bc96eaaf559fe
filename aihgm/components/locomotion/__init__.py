"""Locomotion for the stability level: footstep planning, LIPM/DCM maths, ZMP preview control, the gait timeline
(swing trajectories), leg and whole-body IK, base state estimation, the sole on the ground (centre of pressure,
sole admittance), the external-impulse observer, and the walking controller that joins them
(:class:`WalkingController`: the footstep and timeline planner :class:`GaitPlanner`, the swing's contact events, the
catch policy :class:`CatchPolicy` / :class:`CaptureStepCatch` and the whole-body commander
:class:`WholeBodyCommander`)."""

from aihgm.components.locomotion.catch import CaptureStepCatch, CatchPolicy
from aihgm.components.locomotion.com_plan import capture_footstep, dcm, dcm_offset, lipm_step, omega
from aihgm.components.locomotion.commander import WholeBodyCommander
from aihgm.components.locomotion.estimator import BaseEstimator, BaseState, make_estimator
from aihgm.components.locomotion.footsteps import Foothold, StepLimits, next_footstep, plan_footsteps
from aihgm.components.locomotion.leg_ik import LegIK, RobotKinematics
from aihgm.components.locomotion.params import WalkParams
from aihgm.components.locomotion.planner import GaitPlanner
from aihgm.components.locomotion.walker import JointCommand, WalkingController

__all__ = ["BaseEstimator", "BaseState", "CaptureStepCatch", "CatchPolicy", "Foothold", "GaitPlanner", "JointCommand",
           "LegIK", "RobotKinematics", "StepLimits", "WalkParams", "WalkingController", "WholeBodyCommander",
           "capture_footstep", "make_estimator", "dcm", "dcm_offset", "lipm_step", "next_footstep", "omega",
           "plan_footsteps"]
