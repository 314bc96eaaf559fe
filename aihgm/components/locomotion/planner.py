"""The footstep and timeline planner (:class:`GaitPlanner`): where the feet go and when.

It holds the planted feet and the ground under them, plans footsteps toward the target (:mod:`.footsteps`) and lays
them on the gait timeline (:mod:`.gait`): the piecewise-linear ZMP reference (its knots) and the CoM reference that
the preview controller (:mod:`.preview`) makes of it. At each touchdown it re-anchors the feet and re-plans; it ends
the walk at the target (the stop, an amputee's included, with :class:`.approach.AmputeeApproach`), shortens steps
from a sloped stance sole, and replaces the swing step when a catch, a blocked swing or the slope's limit asks
(:meth:`replace_swing`, :meth:`catch_step`).

The catch policy it works with (``catch``, :class:`.catch.CatchPolicy`) tells it whether a catch is under way (the
stop waits) and when the next swing lifts after a landing."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin

from aihgm.components.locomotion import gait
from aihgm.components.locomotion.approach import AmputeeApproach
from aihgm.components.locomotion.footsteps import Foothold, next_footstep, other, rot, wrap
from aihgm.components.locomotion.leg_ik import SIDES, plane_height, rpy_matrix, yaw_matrix
from aihgm.components.locomotion.params import WalkParams
from aihgm.components.locomotion.preview import DCMPlanTracker, PreviewController
from aihgm.components.locomotion.small_linalg import cross3


_EYE3 = np.eye(3)


def tilt_matrix(normal) -> np.ndarray:
    """The smallest rotation taking the vertical ẑ to ``normal`` (the sole on a plane, before its yaw)."""
    if normal[0] == 0.0 and normal[1] == 0.0:  # level (the usual case: skip the cross product's cost)
        return _EYE3.copy()
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    axis = cross3((0.0, 0.0, 1.0), n)
    s = np.linalg.norm(axis)
    if s < 1e-9:
        return np.eye(3)
    return pin.exp3(axis / s * np.arctan2(s, n[2]))


class GaitPlanner:
    """Footsteps, the gait timeline, the ZMP and CoM references, touchdowns, replanning and the stop.

    Read-outs: ``feet`` (side -> (x, y, z, yaw) of the planted feet), ``steps`` (the planned :class:`.gait.Step`\\ s,
    the first one swinging or next), ``knots`` (the ZMP reference), ``pc`` (the CoM reference's preview controller),
    ``c`` (the CoM reference), ``mode`` ("stand" or "walk"), ``time`` (the plan's clock, s), ``quick_left`` (steps
    still to take with the catch's timing), ``released`` / ``blocked`` / ``reaimed`` (the swing whose foot left the
    ground, the swing cut short by a blocked foot, the last step a catch re-aimed), ``steps_taken``,
    ``slope_limits``."""

    def __init__(self, params: WalkParams, stump: tuple[str, ...]):
        self.p = params
        self.stump = stump  # legs ending in a stump (a point contact, no F/T sensor)
        self.foot_sides = tuple(s for s in SIDES if s not in stump)  # legs with a foot (sole pose, F/T)
        self.approach = AmputeeApproach(params.amputee, stump)
        self.catch = None  # the catch policy (:class:`.catch.CatchPolicy`), set by the walker
        self.time = 0.0
        self.state = None  # the base-state belief of this tick
        self.target: np.ndarray | None = None
        self.heading: float | None = None
        self.steps: list[gait.Step] = []
        self.feet: dict = {}
        self.c = np.zeros(2)
        self.mode = "stand"
        self.steps_taken = 0
        self.slope_limits = 0  # steps shortened by the slope's ``limit_phase``
        self.quick_left = 0  # steps still to take with the recovery timing
        self.released = None  # the swing whose foot has left the ground
        self.blocked = None  # the swing that was cut short by a blocked foot
        self.reaimed = None  # the last step re-aimed by a catch
        self._planned_target = None
        self._offsets = (None, None)

    # -- the walk's start and its target ------------------------------------------------------------------------------
    def start(self, st) -> None:
        """Stand on the first base state ``st``: the feet where it puts them, the CoM reference on its CoM."""
        p = self.p
        self.feet = {}
        for s in SIDES:
            pos, R = st.soles[s]
            self.feet[s] = np.array([pos[0], pos[1], pos[2], np.arctan2(R[1, 0], R[0, 0])])
        for s in self.stump:  # a stump hanging above the ground is put down on the feet's ground
            if self.foot_sides:
                self.feet[s][2] = float(np.mean([self.feet[f][2] for f in self.foot_sides]))
        self.ground = float(np.mean([self.feet[s][2] for s in SIDES]))
        self.normal = {s: np.array([0.0, 0.0, 1.0]) for s in SIDES}  # ground normal under each planted foot
        self.sole_tilt = {s: np.zeros(2) for s in SIDES}  # the sole admittance's (roll, pitch) of each commanded sole
        self.com_height = st.com[2] - self.ground - p.commander.pelvis_drop
        if self.stump and p.amputee.dcm_plan:
            self.pc = DCMPlanTracker(p.preview_dt, self.com_height, p.preview_time)
        else:
            self.pc = PreviewController(p.preview_dt, self.com_height, p.preview_time)
        self.pc.reset(st.com[:2])
        self.c = st.com[:2].copy()
        self.knots = gait.zmp_knots(0.0, st.com[:2], [], self.rest_zmp(self.feet) if self.stump else st.com[:2],
                                    p.timing.start_time if self.stump else 0.0)
        self.mode = "stand"
        self.final_planned = False
        self._stump_down = {s for s in self.stump if st.contact.get(s)}
        self.approach.start()

    def set_target(self, x: float, y: float, heading: float | None = None) -> None:
        self.target = np.array([x, y], float)
        self.heading = None if heading is None else float(heading)
        self.approach.release()

    # -- the feet ------------------------------------------------------------------------------------------------------
    def rest_zmp(self, feet) -> np.ndarray:
        """Where the ZMP rests standing: the feet's midpoint, or for an amputee ``stump_share`` of the way from the
        foot to the stump (the stump bears no moment, so the foot keeps the weight and the CoP margin)."""
        mid = (feet["left"][:2] + feet["right"][:2]) / 2
        if not self.stump or not self.foot_sides:
            return mid
        s, f = self.stump[0], self.foot_sides[0]
        return feet[f][:2] + self.p.amputee.stump_share * (feet[s][:2] - feet[f][:2])

    def midpoint(self) -> np.ndarray:
        return (self.feet["left"][:2] + self.feet["right"][:2]) / 2

    def mean_yaw(self) -> float:
        a, b = self.feet["left"][3], self.feet["right"][3]
        return float(a + wrap(b - a) / 2)

    def foothold(self, side: str) -> Foothold:
        return self.foothold_of(self.feet, side)

    @staticmethod
    def foothold_of(feet, side) -> Foothold:
        f = feet[side]
        return Foothold(side, float(f[0]), float(f[1]), float(f[3]))

    def measured_foot(self, side: str) -> np.ndarray:
        """A sole as the base-state belief puts it, (x, y, z, yaw)."""
        pos, R = self.state.soles[side]
        return np.array([pos[0], pos[1], pos[2], np.arctan2(R[1, 0], R[0, 0])])

    def ground_normal(self, side: str) -> np.ndarray:
        """The ground normal that planning assumes under a foot: its adopted one, or with the sole's ``plan`` the
        normal of its commanded sole (the adopted ground turned by the sole admittance)."""
        p = self.p
        if not (p.sole.admittance and p.sole.plan) or side in self.stump:
            return self.normal[side].copy()
        r, q = self.sole_tilt[side]
        return (self.ground_frame(side) @ rpy_matrix(r, q, 0.0))[:, 2].copy()

    def ground_frame(self, side: str) -> np.ndarray:
        """The planted foot's frame on its adopted ground: the ground's tilt after the foot's yaw."""
        return tilt_matrix(self.normal[side]) @ yaw_matrix(self.feet[side][3])

    @staticmethod
    def lead(feet, side) -> float:
        """How far the foot on ``side`` leads the other foot along its own heading."""
        f, g = feet[side], feet[other(side)]
        return float(rot(f[3])[:, 0] @ (f[:2] - g[:2]))

    # -- walking or standing -------------------------------------------------------------------------------------------
    @property
    def catching(self) -> bool:
        return bool(self.catch is not None and self.catch.catching)

    def wants_to_walk(self) -> bool:
        """The target (or its heading) is farther than standing allows."""
        if self.target is None:
            return False
        lim = self.p.limits
        radius, centre = max(2 * lim.arrive_distance, 0.1), self.midpoint()
        a = self.p.amputee
        if self.stump and a.stop_radius is not None:  # an amputee standing where it stopped: its CoM's rest
            stand = a.stop_radius if a.stand_radius is None else a.stand_radius
            radius, centre = max(radius, stand), self.rest_zmp(self.feet)
        far = np.hypot(*(self.target - centre)) > radius
        turn = self.heading is not None and abs(wrap(self.heading - self.mean_yaw())) > 2 * lim.arrive_heading
        return far or turn

    def stumps_down(self) -> bool:
        """Every stump has touched the ground since the start."""
        return len(self._stump_down) == len(self.stump)

    def stump_touchdowns(self, st) -> None:
        """The stump's first touchdown from the start pose: its foothold is where it landed."""
        for s in self.stump:
            if s not in self._stump_down and st.contact.get(s) and self.mode == "stand":
                self._stump_down.add(s)
                self.feet[s] = self.measured_foot(s)
                zmp_now = gait.sample(self.knots, np.array([self.time]))[0]
                self.knots = gait.zmp_knots(self.time, zmp_now, [], self.rest_zmp(self.feet), self.p.timing.start_time)

    def begin_walking(self) -> None:
        mid, yaw = self.midpoint(), self.mean_yaw()
        local = rot(yaw).T @ (self.target - mid)
        lim = self.p.limits
        turn = np.arctan2(local[1], local[0]) if np.hypot(*local) > lim.face_distance else \
            (0.0 if self.heading is None else wrap(self.heading - yaw))
        first = "left" if (turn > 0.05 or (abs(turn) <= 0.05 and local[1] > 0.05)) else "right"
        a = self.p.amputee
        if self.stump and a.capture and (a.start_stump or abs(turn) <= 0.05 and np.hypot(*local) > lim.face_distance):
            first = self.stump[0]  # straight ahead an amputee starts on the foot (its ankle), the stump swinging
        zmp_now = gait.sample(self.knots, np.array([self.time]))[0]
        self.plan(first, self.time + self.p.timing.start_time, zmp_now, self.time)
        self.mode = "walk"

    # -- planning ------------------------------------------------------------------------------------------------------
    def goal(self, stance: Foothold, lim):
        """The planner's (target, heading, limits) for a step from ``stance`` (:meth:`.AmputeeApproach.goal`)."""
        return self.approach.goal(stance, lim, self.target, self.heading, self.midpoint)

    def stance_zmp(self, feet, stance_side) -> np.ndarray:
        p = self.p.planner
        if stance_side in self.stump:  # a point contact: the ZMP is the point
            return feet[stance_side][:2].copy()
        inward = -1.0 if stance_side == "left" else 1.0  # toward the other foot, in the stance foot's frame
        return feet[stance_side][:2] + rot(feet[stance_side][3]) @ np.array([p.zmp_forward, inward * p.zmp_inward])

    def plan(self, first_swing: str, t_first_lift: float, zmp_now: np.ndarray, t_now: float,
             first: gait.Step | None = None, quick: int = 0) -> None:
        """Footsteps from the current feet to the target, laid out in time from ``t_first_lift``.

        ``first`` fixes the first step (a re-aimed recovery step); ``quick`` steps after it use the recovery timing.
        """
        p, tm, lim = self.p, self.p.timing, self.p.limits
        pl, ct = p.planner, p.catch
        if pl.turn_limits_moving is not None and self.state is not None and \
                np.hypot(*self.state.com_velocity[:2]) > pl.turn_moving_speed:  # turning while walking: less
            lim = replace(lim, max_turn_out=min(lim.max_turn_out, pl.turn_limits_moving[0]),
                          max_turn_in=min(lim.max_turn_in, pl.turn_limits_moving[1]))
        self._planned_target = self.target.copy()
        feet = {s: self.feet[s].copy() for s in SIDES}
        normals = {s: self.ground_normal(s) for s in SIDES}
        stance_side = other(first_swing)
        steps, t = [], t_first_lift
        if first is not None:
            steps.append(first)
            feet[first.side] = first.end.copy()
            if first.normal_end is not None:
                normals[first.side] = first.normal_end.copy()
            stance_side = first.side
            t = first.t_land + self.ds_after(first.side, quick > 0, ct.ds_time if quick else tm.ds_time)
        quick_lim = lim  # the quick steps after a catch turn and advance no more than the catch's ``max_*``
        if ct.max_turn:
            quick_lim = replace(quick_lim, max_turn_out=min(lim.max_turn_out, ct.max_turn[0]),
                                max_turn_in=min(lim.max_turn_in, ct.max_turn[1]))
        if ct.max_forward is not None:
            quick_lim = replace(quick_lim, max_forward=min(lim.max_forward, ct.max_forward))
        arrived_once = False
        horizon = t_now + self.p.preview_time + 1.0
        for k in range(60):
            lim_k = quick_lim if quick > 0 else lim
            if pl.max_lead_increase is not None and first is None and (k or self.mode == "walk"):  # speeding up
                lead = self.lead(feet, stance_side)
                lim_k = replace(lim_k, max_forward=min(lim_k.max_forward, max(lead, 0.0) + pl.max_lead_increase))
            if p.slope.max_forward is not None and normals[stance_side][2] < np.cos(p.sole.deadband):
                lim_k = replace(lim_k, max_forward=min(lim_k.max_forward, p.slope.max_forward))  # shorter on a slope
            hold = self.foothold_of(feet, stance_side)
            nxt, arrived = next_footstep(hold, *self.goal(hold, lim_k))
            swing = nxt.side
            start = feet[swing].copy()
            n = normals[stance_side]  # the ground is taken to continue in the stance foot's plane
            end = np.array([nxt.x, nxt.y, plane_height(feet[stance_side], n, nxt.x, nxt.y), nxt.yaw])
            travel, turn = np.hypot(*(end[:2] - start[:2])), abs(wrap(end[3] - start[3]))
            if arrived and arrived_once and travel < pl.final_skip_travel and turn < pl.final_skip_turn:
                # the closing step would hardly move the foot: stand as they are (the plan counts as ending where
                # it would have, so that the replanning at touchdowns (``final_planned``) is as before)
                t += (ct.ss_time + ct.ds_time) if quick > 0 else (tm.ss_time + tm.ds_time)
                arrived_once = True
                break
            zmp = self.stance_zmp(feet, stance_side)
            fast = quick > 0
            quick -= 1
            ss, ds = (ct.ss_time, ct.ds_time) if fast else (tm.ss_time, tm.ds_time)
            if stance_side in self.stump:  # on a point the CoM cannot be held: a short single support
                ss = min(ss, p.amputee.stump_ss_time)
            elif pl.short_step_ss_time and not fast and travel < pl.short_step_travel and turn > pl.short_step_turn:
                ss = pl.short_step_ss_time  # a step turning in place: no momentum to catch, the swing is short
            elif pl.turn_step_ss_time and not fast and turn > pl.short_step_turn:
                ss = min(ss, pl.turn_step_ss_time)  # a step turning while it travels
            if pl.closing_ss_time is not None and not fast and arrived and arrived_once and not self.stump:
                ss = pl.closing_ss_time  # the closing step: the CoM already brakes over the stance foot
            if p.slope.ss_time is not None and not fast and normals[stance_side][2] < np.cos(p.slope.tilt):
                ss = p.slope.ss_time  # a step from a sole on a slope
            zmp_end = None
            if self.stump and stance_side not in self.stump:  # heel to toe on the foot
                zmp, zmp_end = self.foot_zmp_roll(zmp, feet[stance_side][3])
            ds_end = None
            if stance_side in self.stump and p.amputee.ds_reach < 1.0 and self.foot_sides:
                f = self.foot_sides[0]  # from the foot's stance ZMP at its end (the roll's toe end)
                z_f, z_toe = self.foot_zmp_roll(self.stance_zmp(feet, f), feet[f][3])
                z_f = z_f if z_toe is None else z_toe
                ds_end = z_f + p.amputee.ds_reach * (zmp - z_f)
            steps.append(gait.Step(swing, start, end, zmp, t, t + ss, normal_start=normals[swing].copy(), normal_end=n.copy(),
                                   stance_end=zmp_end, ds_end=ds_end))
            feet[swing] = end
            normals[swing] = n
            stance_side = swing
            t += ss + self.ds_after(swing, fast, ds)
            if self.rest_near(feet):  # the amputee's stop: the step that brings the resting point near the target
                arrived_once = True
                break
            if arrived and self.approach.stopping:  # (the planner's feet-together test is not the stop's)
                arrived = False
            if arrived:  # on the amputee's approach the stump's step beside the foot ends the walk (the foot's ankle
                # stops it; the foot's last landing is the capture's)
                if arrived_once or (swing in self.stump and self.approach.yaw is not None):
                    break
                arrived_once = True
            else:
                arrived_once = False
            if t > horizon + 5.0:  # the rest is replanned at later touchdowns
                break
        self.final_planned = arrived_once and len(steps) > 0 and t <= horizon + 5.0
        self.steps = steps
        self.knots = gait.zmp_knots(t_now, zmp_now, steps, self.rest_zmp(feet), tm.end_time)

    def foot_zmp_roll(self, zmp, yaw: float) -> tuple[np.ndarray, np.ndarray | None]:
        """An amputee's foot stance ZMP from heel to toe, (start, end): from ``zmp_roll`` behind to as far ahead of
        the point ``zmp_roll_centre`` ahead of the stance ZMP ``zmp`` (no roll: (zmp, None))."""
        a = self.p.amputee
        if not a.zmp_roll:
            return zmp, None
        roll = rot(yaw) @ np.array([a.zmp_roll, 0.0])
        mid = zmp + rot(yaw) @ np.array([a.zmp_roll_centre, 0.0])
        return mid - roll, mid + roll

    def ds_after(self, landed: str, fast: bool, ds: float) -> float:
        """The double support after ``landed`` touches down: an amputee's foot, whose ankle takes the weight at once,
        has the amputee's ``foot_ds_time`` (the stump lifting sooner) except in recovery steps; otherwise ``ds``."""
        a = self.p.amputee
        if self.stump and landed in self.foot_sides and not fast and a.foot_ds_time is not None:
            return a.foot_ds_time
        return ds

    def zmp_now(self) -> np.ndarray:
        """The ZMP reference now."""
        return gait.sample(self.knots, np.array([self.time]))[0]

    def target_moved(self) -> bool:
        return self._planned_target is None or np.hypot(*(self._planned_target - self.target)) > 1e-6

    # -- the stop ------------------------------------------------------------------------------------------------------
    def rest_near(self, feet) -> bool:
        """The amputee's stop (``stop_radius``): on the approach, the resting point of ``feet`` (where the CoM, and the
        pelvis over it, will stand: :meth:`rest_zmp`) within the radius of the target and the foot within
        ``stop_stagger`` of the stump along its yaw (not while a catch is under way)."""
        a = self.p.amputee
        if not self.approach.stopping or not self.foot_sides or self.catching:
            return False
        f = feet[self.foot_sides[0]]
        stagger = (rot(f[3]).T @ (feet[self.stump[0]][:2] - f[:2]))[0]
        return bool(np.hypot(*(self.target - self.rest_zmp(feet))) < a.stop_radius and
                    abs(stagger) <= a.stop_stagger)

    # -- touchdowns and replanning -------------------------------------------------------------------------------------
    def touchdown(self, step: gait.Step, replan: bool = True) -> None:
        """``step`` has landed: the feet re-anchored where the belief puts them, the step off the plan, and the rest
        re-planned where the plan no longer holds."""
        p = self.p
        # the plan lives in the estimator's frame: both feet where leg odometry puts them now (the landed foot's
        # real landing error, the stance foot's slip), so the CoM reference and its estimate compare like with like
        if p.planner.measured_feet:
            for s in SIDES:
                self.feet[s] = self.measured_foot(s)
        else:
            self.feet[step.side] = step.end.copy()
        if p.sole.admittance and p.sole.plan and step.normal_end is not None and \
                step.side in self.foot_sides:  # the landed sole stays at the attitude it swung to
            R = self.ground_frame(step.side).T @ tilt_matrix(step.normal_end) @ yaw_matrix(self.feet[step.side][3])
            self.sole_tilt[step.side] = pin.rpy.matrixToRpy(R)[:2]
        self.steps_taken += 1
        if self.stump and step.side in self.foot_sides and (p.amputee.crab or p.amputee.crab_gain):
            self.approach.update_crab(self.midpoint(), self.mean_yaw())
        self.steps.pop(0)
        if self.stump and step.side in self.foot_sides and self.rest_near(self.feet):
            self.steps = []  # stand on the feet as they are
            zmp_now = gait.sample(self.knots, np.array([self.time]))[0]
            self.knots = gait.zmp_knots(self.time, zmp_now, [], self.rest_zmp(self.feet), p.timing.end_time)
            self.final_planned = True
            return
        self.quick_left = max(0, self.quick_left - 1)
        if not self.steps or not replan:
            return
        # the amputee's approach is re-planned at every landing but the last (the stump closing beside the foot)
        approach = self.stump and self.approach.yaw is not None and len(self.steps) > 1
        t_lift = self.steps[0].t_lift if self.catch is None else self.catch.lift_after_landing(step)
        if not self.final_planned or self.target_moved() or self.quick_left or approach or \
                t_lift < self.steps[0].t_lift:
            zmp_now = gait.sample(self.knots, np.array([self.time]))[0]
            self.plan(self.steps[0].side, t_lift, zmp_now, self.time, quick=self.quick_left)

    def shift_timeline(self, shift: float) -> None:
        """Steps after the current one move by ``shift`` in time; the ZMP reference is rebuilt on their footholds."""
        for later in self.steps[1:]:
            later.t_lift += shift
            later.t_land += shift
        feet = {s: self.feet[s].copy() for s in SIDES}
        for later in self.steps:
            feet[later.side] = later.end
        zmp_now = gait.sample(self.knots, np.array([self.time]))[0]
        self.knots = gait.zmp_knots(self.time, zmp_now, self.steps, self.rest_zmp(feet), self.p.timing.end_time)

    def replace_swing(self, step: gait.Step, new: gait.Step, quick: int) -> None:
        """``new`` replaces the swing (or next) step ``step``; the steps after it are re-planned from it, ``quick`` of
        them with the catch's timing."""
        if self.released is step:
            self.released = new
        zmp_now = gait.sample(self.knots, np.array([self.time]))[0]
        self.plan(step.side, new.t_lift, zmp_now, self.time, first=new, quick=quick)

    def catch_step(self, step: gait.Step, new: gait.Step, quick: int) -> None:
        """A catch re-aimed ``step`` as ``new``: it and ``quick`` steps after it take the catch's timing."""
        if self.released is step:
            self.released = new
        self.reaimed = new
        self.quick_left = quick + 1
        zmp_now = gait.sample(self.knots, np.array([self.time]))[0]
        self.plan(step.side, new.t_lift, zmp_now, self.time, first=new, quick=quick)

    def follow_stance_plane(self, st, swinging: gait.Step | None) -> None:
        """Until its descent the swing's foothold follows the stance sole's plane as that sole conforms (the sole's
        ``plan``), and a foothold height chained from an older plan (made on a ramp) is corrected; mm of odometry
        drift on level ground leave the plan as it was."""
        p = self.p
        if not (swinging is not None and swinging.side in self.foot_sides and swinging is not self.blocked and
                st.contact.get(other(swinging.side)) and
                self.time < swinging.t_lift + 0.6 * (swinging.t_land - swinging.t_lift)):
            return
        stance = other(swinging.side)
        n, f = self.ground_normal(stance), self.feet[stance]
        level = np.cos(p.sole.deadband)
        z = plane_height(f, n, swinging.end[0], swinging.end[1])
        if n[2] < level or (swinging.normal_end is not None and swinging.normal_end[2] < level) or \
                abs(z - swinging.end[2]) > p.sole.plan_height_tolerance:
            swinging.end[2] = z
            swinging.normal_end = n

    def limit_on_slope(self, st) -> None:
        """A step planned before its stance sole conformed to a slope (the slope's ``limit_phase``): before that phase
        of its swing, with the stance sole believed tilted beyond ``tilt``, a foothold more than ``max_forward`` ahead
        of it (its frame, x) comes back to that, its height on the stance plane. Not yet moving horizontally (phase ≤
        the lift fraction: minimum jerk, no horizontal velocity) the step keeps its lift and only its foothold
        changes; later it is re-targeted from where the foot is (:func:`.gait.retarget`), landing when planned. The
        steps after it are re-planned (from the slope: ``max_forward`` as well)."""
        p, t = self.p, self.time
        sl = p.slope
        step = self.steps[0]
        stance = other(step.side)
        if step is self.reaimed or step is self.blocked or step.side not in self.foot_sides or \
                stance not in self.foot_sides or not st.contact.get(stance):
            return
        phase = (t - step.t_lift) / (step.t_land - step.t_lift)
        n = self.ground_normal(stance)
        if phase > sl.limit_phase or n[2] >= np.cos(sl.tilt):
            return
        f = self.feet[stance]
        R = rot(f[3])
        local = R.T @ (step.end[:2] - f[:2])
        if local[0] <= sl.max_forward + 0.01:
            return
        local[0] = sl.max_forward
        end = step.end.copy()
        end[:2] = f[:2] + R @ local
        end[2] = plane_height(f, n, end[0], end[1])
        if phase <= p.timing.lift_fraction:  # (minimum jerk: no horizontal motion yet)
            new = replace(step, end=end, normal_end=n.copy())
        else:
            new = gait.retarget(step, t, end, step.t_land, p.timing.swing_height, p.timing.lift_fraction)
            new.normal_end = n.copy()
        self.slope_limits += 1
        self.replace_swing(step, new, self.quick_left)

    # -- the timeline over a tick --------------------------------------------------------------------------------------
    def swinging(self) -> gait.Step | None:
        """The step swinging now (None: both feet planted)."""
        return self.steps[0] if (self.steps and self.steps[0].t_lift <= self.time < self.steps[0].t_land) else None

    def expected_contact(self) -> dict | None:
        """The contacts this tick's plan predicts (side -> in contact); None: standing."""
        swinging = self.swinging()
        if swinging is None:
            return None
        return {other(swinging.side): True,
                swinging.side: self.time > swinging.t_lift + 0.6 * (swinging.t_land - swinging.t_lift)}

    def advance(self) -> None:
        """The CoM reference over this tick (the preview's samples), the clock one tick on, the steps landing by then
        touched down, and standing once the last weight shift is over."""
        p = self.p
        n_sub = int(round(p.period / p.preview_dt))
        key = (p.preview_dt, self.pc.horizon + n_sub)
        if self._offsets[0] != key:  # (the sample offsets, computed once: the same numbers)
            self._offsets = (key, p.preview_dt * (1 + np.arange(self.pc.horizon + n_sub)))
        ref = gait.sample(self.knots, self.time + self._offsets[1])
        step = getattr(self.pc, "step", None) or self.pc.advance
        for k in range(n_sub):
            step(ref[k:])
        self.time += p.period
        # step events at the end of this tick
        while self.steps and self.steps[0].t_land <= self.time + 1e-9:
            step = self.steps[0]
            self.touchdown(step)
        if self.mode == "walk" and not self.steps and self.time >= self.knots[-2, 0]:
            self.mode = "stand"
        self.c = self.pc.com

    # -- the references ------------------------------------------------------------------------------------------------
    def reference_dcm(self, w: float) -> np.ndarray:
        """The CoM reference's DCM, c_ref + ċ_ref/ω (the preview controller's state)."""
        return self.pc.x[0] + self.pc.x[1] / w

    def plan_dcm(self, t0: float, w: float) -> np.ndarray:
        """The DCM of the current ZMP plan at ``t0``: ξ(t0) = ω ∫ e^{−ω(s−t0)} z(s) ds (the bounded solution)."""
        ts = t0 + self.p.preview_dt * np.arange(int(4.0 / self.p.preview_dt))
        k = np.exp(-w * (ts - t0))
        return (k[:, None] * gait.sample(self.knots, ts)).sum(0) / k.sum()

    # -- the swing trajectory ------------------------------------------------------------------------------------------
    def turning(self, step: gait.Step) -> bool:
        """Whether ``step`` turns its foot more than ``short_step_turn`` (the turning terms act on such steps only)."""
        return abs(wrap(step.end[3] - step.start[3])) > self.p.planner.short_step_turn

    def yaw_fraction(self, step: gait.Step) -> float | None:
        """The swing foot's yaw window (the swing's ``yaw_lift``) for a turning step; None: its horizontal motion's."""
        return self.p.swing.yaw_lift if self.p.swing.yaw_lift is not None and self.turning(step) else None

    def swing_pose(self, step: gait.Step, t: float) -> np.ndarray:
        """The swing sole's planned pose (x, y, z, yaw) at ``t``."""
        tm = self.p.timing
        return gait.swing_pose(step, t, tm.swing_height, tm.lift_fraction, self.yaw_fraction(step))

    def sole_acceleration(self, swing: gait.Step, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The swing sole's planned acceleration (x, y, z, yaw) at ``t`` by central differences (h = 10 ms), and its
        planned pose then."""
        tm, h = self.p.timing, 0.01
        m_yaw = self.yaw_fraction(swing)
        poses = [gait.swing_pose(swing, t + k * h, tm.swing_height, tm.lift_fraction, m_yaw) for k in (-1, 0, 1)]
        return (poses[2] - 2 * poses[1] + poses[0]) / h**2, poses[1]
