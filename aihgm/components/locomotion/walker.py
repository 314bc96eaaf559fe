"""The walking controller of the stability level (25 Hz): target → footsteps → ZMP preview → whole-body IK → set points.

:class:`WalkingController` is the composition the rest of the code constructs. Each tick it
1. reads the base-state belief (IMU + leg kinematics + foot loads, :mod:`.estimator`; :meth:`~WalkingController.update`
   updates its own, :meth:`~WalkingController.act` takes one);
2. lets the footstep and timeline planner (:class:`.planner.GaitPlanner`) start or end the walk, and re-plan where
   the swing foot's contacts say so (:class:`.swing_events.SwingContacts`: a contact late in the swing ends the step
   early, a horizontal push on the foot lands it where it is) or the stance sole lies on a slope;
3. lets the catch policy (:class:`.catch.CatchPolicy`, by default :class:`.catch.CaptureStepCatch`) re-aim the swing
   (or next) step when the low-passed DCM error exceeds its threshold (a push);
4. advances the plan's CoM reference (the cart-table ZMP preview controller, :mod:`.preview`) over the tick and
   touches down the steps landing by its end;
5. has the whole-body commander (:class:`.commander.WholeBodyCommander`) solve the whole-body IK for the CoM
   reference (a clipped DCM feedback shifting it), the soles (admitted onto the ground they stand on) and the pelvis,
   and return joint set points for the end of the tick, their rate and feedforward torques (:class:`JointCommand`).

Because the joint impedance is stiff, the real CoM follows the commanded one: what the LIPM mismatch broke in a
pendulum-driven walker is absorbed by commanding the CoM, not the pelvis. It sees only the proprioception and its
target.
"""

from __future__ import annotations

import numpy as np

from aihgm.components.locomotion.catch import CaptureStepCatch, CatchPolicy
from aihgm.components.locomotion.commander import JointCommand, WholeBodyCommander
from aihgm.components.locomotion.estimator import BaseEstimator, make_estimator
from aihgm.components.locomotion.leg_ik import RobotKinematics
from aihgm.components.locomotion.params import WalkParams
from aihgm.components.locomotion.planner import GaitPlanner, tilt_matrix
from aihgm.components.locomotion.swing_events import SwingContacts

__all__ = ["JointCommand", "WalkingController", "tilt_matrix"]


class WalkingController:
    """Walks the pelvis to ``set_target(x, y, heading)`` and stands there; arms follow ``set_arms``.

    Its parts: ``plan`` (:class:`.planner.GaitPlanner`), ``swing`` (:class:`.swing_events.SwingContacts`), ``catch``
    (:class:`.catch.CatchPolicy`), ``commander`` (:class:`.commander.WholeBodyCommander`), ``est`` (the base-state
    estimator) and ``kin`` (the robot model). The catch policy is the class attribute ``catch_policy``, built as
    ``catch_policy(plan, est, params, mass)`` (a subclass may name another :class:`.catch.CatchPolicy`)."""

    catch_policy: type[CatchPolicy] = CaptureStepCatch

    def __init__(self, joints: tuple[str, ...], params: WalkParams = WalkParams(), start=(0.0, 0.0, 0.0),
                 arm_setpoints: dict | None = None, payload_kg: float = 0.0, carrying: bool | None = None,
                 estimator: BaseEstimator | None = None):
        """``payload_kg``: a carried load's mass, put in the model; ``carrying``: whether the hands carry a load at
        all, its mass modelled or not (None: when ``payload_kg`` is). ``estimator``: the base-state belief this
        policy reads (the stability level's, :func:`make_estimator`; None: its own, for :meth:`update`)."""
        self.joints = tuple(joints)
        # a carried load the task declares is in the model
        self.kin = estimator.kin if estimator is not None else RobotKinematics(self.joints, payload_kg)
        self.stump = self.kin.amputated  # legs ending in a stump (a point contact, no F/T sensor)
        if self.stump:
            params = params.for_amputee()
        carrying = bool(payload_kg) if carrying is None else carrying
        if carrying:  # carrying a load: shorter steps
            params = params.for_carrying()
        self.p = params
        self.est = estimator if estimator is not None else make_estimator(self.kin, params)
        self.start = start
        self.plan = GaitPlanner(params, self.stump)
        self.swing = SwingContacts(self.plan, params)
        self.catch = self.catch_policy(self.plan, self.est, params, self.kin.mass)
        self.plan.catch = self.catch
        self.commander = WholeBodyCommander(self.joints, self.kin, self.plan, self.est, self.catch, params)
        self.initialised = False
        if arm_setpoints:
            self.set_arms(arm_setpoints)

    # -- commands from above -------------------------------------------------------------------------------------------
    def set_target(self, x: float, y: float, heading: float | None = None) -> None:
        self.plan.set_target(x, y, heading)

    def set_arms(self, setpoints: dict) -> None:
        """Arm joint set points from the arm components, held by the whole-body IK from the next tick on."""
        self.commander.set_arms(setpoints)

    @property
    def fuses_imu(self) -> bool:
        """The estimator wants the accelerometer between ticks (:meth:`imu_sample`)."""
        return self.est.fusion is not None

    def imu_sample(self, accelerometer, orientation, dt: float) -> None:
        """A pelvis IMU sample between ticks (the joint loop's rate), for the estimator's velocity fusion."""
        self.est.imu_sample(accelerometer, orientation, dt)

    # -- read-outs -----------------------------------------------------------------------------------------------------
    @property
    def arrived(self) -> bool:
        return self.initialised and self.plan.mode == "stand" and not self.plan.wants_to_walk()

    @property
    def state(self):
        """The base-state belief of the last tick (None before the first)."""
        return self.plan.state

    @property
    def time(self) -> float:
        """The walker's clock (s): the end of the last tick."""
        return self.plan.time

    @time.setter
    def time(self, value: float) -> None:
        self.plan.time = value

    @property
    def mode(self) -> str:
        """"stand" or "walk"."""
        return self.plan.mode

    @property
    def steps(self) -> list:
        """The planned steps (:class:`.gait.Step`), the first one swinging or next."""
        return self.plan.steps

    @property
    def feet(self) -> dict:
        """The planted feet, side -> (x, y, z, yaw)."""
        return self.plan.feet

    @property
    def c(self):
        """The CoM reference (x, y)."""
        return self.plan.c

    @property
    def planned_zmp(self) -> np.ndarray:
        """The ZMP the preview controller plans now (the efference copy the stability level's pendulum predicts from)."""
        return np.asarray(self.plan.pc.zmp, float).copy()

    @property
    def target(self):
        return self.plan.target

    @property
    def heading(self):
        return self.plan.heading

    @property
    def steps_taken(self) -> int:
        return self.plan.steps_taken

    @property
    def recoveries(self) -> int:
        """Steps the catch re-aimed."""
        return self.catch.recoveries

    @property
    def last_recovery(self) -> dict:
        """The catch's description of its last re-aimed step (AttributeError before the first)."""
        return self.catch.last_recovery

    @property
    def early_touchdowns(self) -> int:
        return self.swing.early_touchdowns

    @property
    def blocked_swings(self) -> int:
        return self.swing.blocked_swings

    @property
    def slope_limits(self) -> int:
        """Steps shortened by the slope's in-swing limit."""
        return self.plan.slope_limits

    @property
    def _released(self):
        """(kept for ``tests/tasks/test_walk.py``) the swing whose foot has left the ground: ``plan.released``."""
        return self.plan.released

    # -- the 25 Hz tick ------------------------------------------------------------------------------------------------
    def expected_contact(self) -> dict | None:
        """The contacts this tick's plan predicts (side -> in contact), for the base-state belief; None: standing."""
        return self.plan.expected_contact()

    def update(self, prop) -> JointCommand:
        """One tick with its own belief update: :meth:`act` on ``self.est``'s base state."""
        first = None if self.initialised else self.est.initialise(prop, self.start[:2])
        return self.act(prop, self.est.update(prop, self.expected_contact()), first)

    def act(self, prop, st, first=None) -> JointCommand:
        """One 25 Hz tick of the policy on the base-state belief ``st`` (``first``: the belief's initial state, on
        the first tick); returns the descending command to the joint level."""
        if not self.initialised:
            self.initialise(prop, st if first is None else first)
        p, plan = self.p, self.plan
        swinging = plan.swinging()
        plan.state = st
        plan.stump_touchdowns(st)
        self.swing.check(prop, st, swinging)
        if plan.mode == "stand" and plan.wants_to_walk() and plan.stumps_down():
            plan.begin_walking()
        if p.sole.admittance:
            self.commander.sole_admittance(prop, st, swinging)
            if p.sole.plan:
                plan.follow_stance_plane(st, swinging)
        if p.slope.limit_phase is not None and p.slope.max_forward is not None and plan.mode == "walk" and plan.steps:
            plan.limit_on_slope(st)
        self.catch.act(prop, st)
        plan.advance()
        return self.commander.command(prop, plan.state)

    def initialise(self, prop, st) -> None:
        """Stand and plan from the first base state ``st`` (the estimator's :meth:`~BaseEstimator.initialise`) and
        the proprioception ``prop`` (the IK's seed); :meth:`act` calls it on its first tick."""
        self.plan.start(st)
        self.commander.start(prop, st)
        self.initialised = True
