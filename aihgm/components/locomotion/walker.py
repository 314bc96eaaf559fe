"""The walking controller of the stability level (25 Hz): target → footsteps → ZMP preview → whole-body IK → set points.

Each tick it
1. estimates the base state from proprioception (IMU + leg kinematics + foot loads, :mod:`.estimator`);
2. (re)plans footsteps toward the target (:mod:`.footsteps`) at every touchdown and lays them on a timeline
   (:mod:`.gait`) whose ZMP reference is piecewise linear (held on the stance foot, moving in double support);
3. advances the cart-table ZMP preview controller (:mod:`.preview`) four 10 ms samples, giving the CoM reference;
   a DCM feedback term (estimate vs reference, clipped) shifts the commanded CoM; when the low-passed DCM error
   exceeds a threshold (a push) the reference restarts from the estimate and the swing (or next) foot is re-aimed at
   the capture point u = ξ(T) − b, landing sooner, with two quick steps after it (:meth:`_recover`); a foot's F/T
   contact late in its swing ends the step early (:meth:`_early_touchdown`);
4. solves the whole-body IK (:mod:`.wbik`): the *real* multi-body CoM on the reference, both soles on their
   footholds or swing trajectory (a loaded sole turned onto the ground it stands on, :meth:`_sole_admittance`),
   the pelvis upright at its height with the gait's yaw;
5. returns joint set points for the end of the tick, their rate (the joint level ramps between ticks) and
   feedforward torques g(q) − Σ Jᵀf for the planned contact wrenches (the planned ZMP and CoM acceleration).

Because the joint impedance is stiff, the real CoM follows the commanded one: what the LIPM mismatch broke in a
pendulum-driven walker is absorbed by commanding the CoM, not the pelvis. It sees only the proprioception and its
target.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from aihgm.body.valkyrie_table import JOINTS, NOMINAL_POSE
from aihgm.components.impedance import default_gains
from aihgm.components.locomotion import gait
from aihgm.components.locomotion.com_plan import dcm_offset
from aihgm.components.locomotion.estimator import BaseEstimator, make_estimator
from aihgm.components.locomotion.footsteps import Foothold, StepLimits, next_footstep, other, rot, wrap
from aihgm.components.locomotion.impulse import ImpulseObserver
from aihgm.components.locomotion.leg_ik import SIDES, LegIK, RobotKinematics, plane_height, rpy_matrix, yaw_matrix
from aihgm.components.locomotion.params import WalkParams
from aihgm.components.locomotion.preview import GRAVITY, DCMPlanTracker, PreviewController
from aihgm.components.locomotion.small_linalg import cross3, solve
from aihgm.components.locomotion.sole import SOLE_MAX, SOLE_MIN, admit_sole_tilt, sole_cop
from aihgm.components.locomotion.wbik import WholeBodyIK


_SWING_DAMPING = 1e-4 * np.eye(6)  # λ²I of the swing leg's acceleration solve


@dataclass
class JointCommand:
    """The descending message to the joint level: a set-point ramp over the tick, gains and feedforward torque."""

    q: np.ndarray  # set points at the end of the tick (simulator joint order)
    dq: np.ndarray  # set-point rate over the tick
    tau: np.ndarray  # feedforward torque
    kp: np.ndarray
    kd: np.ndarray
    period: float = 0.04

    def torque(self, q_hat: np.ndarray, dq_hat: np.ndarray, elapsed: float, effort: np.ndarray) -> np.ndarray:
        """Joint impedance about the ramp q_d(t) = q − q̇_d (period − t), plus feedforward, clipped at the effort.

        ``elapsed`` is the time since the tick (the first physics step after it has elapsed = dt).
        """
        q_d = self.q - self.dq * max(self.period - elapsed, 0.0)
        tau = self.kp * (q_d - q_hat) + self.kd * (self.dq - dq_hat) + self.tau
        return np.minimum(np.maximum(tau, -effort), effort)  # clipped (np.clip's wrapper costs more at 500 Hz)


def tilt_matrix(normal) -> np.ndarray:
    """The smallest rotation taking the vertical ẑ to ``normal`` (the sole on a plane, before its yaw)."""
    if normal[0] == 0.0 and normal[1] == 0.0:  # level (the usual case: skip the cross product's cost)
        return np.eye(3)
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    axis = cross3((0.0, 0.0, 1.0), n)
    s = np.linalg.norm(axis)
    if s < 1e-9:
        return np.eye(3)
    return pin.exp3(axis / s * np.arctan2(s, n[2]))


class WalkingController:
    """Walks the pelvis to ``set_target(x, y, heading)`` and stands there; arms follow ``set_arms``."""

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
            params = replace(params, timing=params.amputee_timing,
                             limits=replace(params.limits, max_forward=params.amputee_max_forward,
                                            width=params.amputee_width, max_turn_out=0.40, max_turn_in=0.20,
                                            face_distance=0.7),
                             reach_width_min=params.amputee_reach_width_min,
                             recover_threshold=params.amputee_recover_threshold,
                             recover_threshold_lateral=params.amputee_recover_threshold_lateral,
                             recover_ss_time=params.amputee_recover_ss_time,
                             # the amputee keeps the slower turning and timeline of before the walking-speed tuning
                             recover_max_turn=None, short_step_ss_time=None, early_touchdown_shift_min_travel=0.0,
                             # ... the catch of before its CoP / momentum / share terms (its distance: 3.0 m), and
                             # the stop's closing step and turning steps' timing of before
                             recover_cop_weight=0.0, recover_momentum=False, recover_share=1.0,
                             final_skip_travel=0.0, turn_step_ss_time=None)
        carrying = bool(payload_kg) if carrying is None else carrying
        if carrying and params.carry_max_forward is not None:  # carrying a load: shorter steps
            params = replace(params, limits=replace(params.limits, max_forward=min(params.limits.max_forward,
                                                                                  params.carry_max_forward)))
        self.p = params
        self.sides = SIDES  # every leg is placed by the IK (a stump by its end point)
        self.foot_sides = tuple(s for s in SIDES if s not in self.stump)  # legs with a foot (sole pose, F/T)
        self.ik = WholeBodyIK(self.kin, iterations=params.ik_iterations)
        self.leg_ik = LegIK(self.kin)
        self.leg_ik_q: dict = {}
        self.est = estimator if estimator is not None else make_estimator(self.kin, params)
        self.start = start
        self.q_nominal = np.array([NOMINAL_POSE[n] for n in self.joints])
        self.q_set = self.q_nominal.copy()
        self.leg_names = {s + j for s in SIDES for j in ("HipYaw", "HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll")}
        self.fixed_idx = np.array([i for i, n in enumerate(self.joints) if n not in self.leg_names])
        self.arms: dict[str, float] = {}
        self.initialised = False
        if arm_setpoints:
            self.set_arms(arm_setpoints)
        gains = default_gains(self.joints)
        self.kp, self.kd = gains.kp.copy(), gains.kd.copy()
        # a swinging leg's damping raised toward ζ ≈ 0.5 (hip ≈ 4.8 kg·m², knee ≈ 0.7 kg·m²): the default K_d
        # (ζ ≈ 0.14 at the hip) lets a fast swing overshoot its foothold by 10 cm
        self.kd_swing = {}
        for s in SIDES:
            kd = self.kd.copy()
            for suffix, value in params.leg_damping:
                if s + suffix in self.joints:
                    kd[self.joints.index(s + suffix)] = value
            self.kd_swing[s] = kd
        effort = {j.name: j.effort for j in JOINTS}
        self.effort = np.array([effort[n] for n in self.joints])
        self.target: np.ndarray | None = None
        self.heading: float | None = None
        self.initialised = False
        self.time = 0.0
        self.state = None
        self.steps_taken = 0
        self.recoveries = 0
        self.early_touchdowns = 0
        self._released = None
        self._blocked = None  # the swing that was cut short by a blocked foot
        self._reaimed = None  # the last step re-aimed by the step adjustment
        self.blocked_swings = 0
        self.slope_limits = 0  # steps shortened by ``slope_limit_phase``
        self.quick_left = 0  # steps still to take with the recovery timing
        self.err_f = np.zeros(2)  # low-passed DCM error
        self.recovering = False
        self.steps: list[gait.Step] = []
        self.c = np.zeros(2)
        self._planned_target = None
        self._approach_yaw = None  # the amputee's held approach heading (``amputee_approach``), set when within reach
        self._crab = 0.0  # the amputee's crab angle estimate (``amputee_crab``), rad, positive: walking right of yaw
        self._crab_mid = None  # the feet's midpoint and mean yaw at the foot's last landing
        self.impulse = ImpulseObserver(self.kin.mass, params.period, params.recover_impulse_window,
                                       params.recover_impulse)  # (for ``recover_push_wait``)

    # -- commands from above ---------------------------------------------------------------------------------
    def set_target(self, x: float, y: float, heading: float | None = None) -> None:
        self.target = np.array([x, y], float)
        self.heading = None if heading is None else float(heading)
        self._approach_yaw = None

    def set_arms(self, setpoints: dict) -> None:
        """Arm joint set points from the arm components, held by the whole-body IK from the next tick on."""
        for name, angle in setpoints.items():
            if name not in self.joints or name in self.leg_names:
                raise KeyError(f"set_arms: {name!r} is not an arm or torso joint of this robot")
            self.arms[name] = float(angle)
            if self.initialised:
                self.q_fixed[self.joints.index(name)] = float(angle)

    @property
    def fuses_imu(self) -> bool:
        """The estimator wants the accelerometer between ticks (:meth:`imu_sample`)."""
        return self.est.fusion is not None

    def imu_sample(self, accelerometer, orientation, dt: float) -> None:
        """A pelvis IMU sample between ticks (the joint loop's rate), for the estimator's velocity fusion."""
        self.est.imu_sample(accelerometer, orientation, dt)

    # -- state ---------------------------------------------------------------------------------------------------
    def _init(self, prop, st) -> None:
        """Plan from the first base state ``st`` (the estimator's :meth:`~BaseEstimator.initialise`)."""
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
        self.pelvis_height = st.pelvis[2] - self.ground - self.p.pelvis_drop
        self.com_height = st.com[2] - self.ground - self.p.pelvis_drop
        if self.stump and self.p.amputee_dcm_plan:
            self.pc = DCMPlanTracker(self.p.preview_dt, self.com_height, self.p.preview_time)
        else:
            self.pc = PreviewController(self.p.preview_dt, self.com_height, self.p.preview_time)
        self.pc.reset(st.com[:2])
        self.c = st.com[:2].copy()
        self.knots = gait.zmp_knots(0.0, st.com[:2], [], self._rest_zmp(self.feet) if self.stump else st.com[:2],
                                    self.p.timing.start_time if self.stump else 0.0)
        self.mode = "stand"
        self.final_planned = False
        self.ik.seed(st.pelvis, st.R, np.asarray(prop.q, float))
        self.q_set = np.array(prop.q, float)
        self.q_fixed = self.q_set.copy()
        self.q_fixed[self.joints.index("torsoYaw")] = 0.0
        for n in ("torsoPitch", "torsoRoll"):
            self.q_fixed[self.joints.index(n)] = 0.0
        for name, angle in self.arms.items():
            self.q_fixed[self.joints.index(name)] = angle
        self.dcm_error = np.zeros(2)
        self._stump_down = {s for s in self.stump if st.contact.get(s)}
        if self.stump:  # the crab toward the stump: positive (right of the yaw) for a right stump
            self._crab = self.p.amputee_crab * (1.0 if self.stump[0] == "right" else -1.0)
        self.initialised = True

    def _rest_zmp(self, feet) -> np.ndarray:
        """Where the ZMP rests standing: the feet's midpoint, or for an amputee ``amputee_stump_share`` of the way
        from the foot to the stump (the stump bears no moment, so the foot keeps the weight and the CoP margin)."""
        mid = (feet["left"][:2] + feet["right"][:2]) / 2
        if not self.stump or not self.foot_sides:
            return mid
        s, f = self.stump[0], self.foot_sides[0]
        return feet[f][:2] + self.p.amputee_stump_share * (feet[s][:2] - feet[f][:2])

    def _midpoint(self) -> np.ndarray:
        return (self.feet["left"][:2] + self.feet["right"][:2]) / 2

    def _mean_yaw(self) -> float:
        a, b = self.feet["left"][3], self.feet["right"][3]
        return float(a + wrap(b - a) / 2)

    def _foothold(self, side: str) -> Foothold:
        f = self.feet[side]
        return Foothold(side, float(f[0]), float(f[1]), float(f[3]))

    @property
    def arrived(self) -> bool:
        return self.initialised and self.mode == "stand" and not self._wants_to_walk()

    def _wants_to_walk(self) -> bool:
        if self.target is None:
            return False
        lim = self.p.limits
        radius, centre = max(2 * lim.arrive_distance, 0.1), self._midpoint()
        p = self.p
        if self.stump and p.amputee_stop_radius is not None:  # an amputee standing where it stopped: its CoM's rest
            stand = p.amputee_stop_radius if p.amputee_stand_radius is None else p.amputee_stand_radius
            radius, centre = max(radius, stand), self._rest_zmp(self.feet)
        far = np.hypot(*(self.target - centre)) > radius
        turn = self.heading is not None and abs(wrap(self.heading - self._mean_yaw())) > 2 * lim.arrive_heading
        return far or turn

    # -- planning ------------------------------------------------------------------------------------------------
    def _goal(self, stance: Foothold, lim: StepLimits):
        """The planner's (target, heading, limits) for a step from ``stance``: the target itself (for an amputee
        turned by its crab estimate γ, :meth:`_crabbed`), or on an amputee's approach (``amputee_approach``) its
        projection on the held heading's line through the centre c the step starts from,
        p = c + e m·(g − c) + n clip(m⊥·(g − c), ±a), m = R(−γ) e the walking direction (e without a crab estimate),
        with the heading held and no facing."""
        p = self.p
        if not self.stump or p.amputee_approach is None:
            return self.target, self.heading, lim
        if self._approach_yaw is None:
            d = self.target - self._midpoint()
            if np.hypot(*d) > p.amputee_approach:  # the bearing turned by the crab: the target turned about the centre
                return self._crabbed(stance, lim), self.heading, lim
            self._approach_yaw = float(np.arctan2(d[1], d[0])) + self._crab if self.heading is None else self.heading
        c = self._step_centre(stance, lim)
        e = np.array([np.cos(self._approach_yaw), np.sin(self._approach_yaw)])
        n = np.array([-e[1], e[0]])
        g = self.target - c
        if self._crab:  # the walk goes along m, γ right of the heading: the target's distance along it and across
            m = rot(-self._crab) @ e
            along, across = m @ g, np.array([-m[1], m[0]]) @ g
        else:
            along, across = e @ g, n @ g
        goal = c + e * along + n * np.clip(across, -p.amputee_approach_lateral, p.amputee_approach_lateral)
        arrive = lim.arrive_distance if p.amputee_approach_arrive is None else p.amputee_approach_arrive
        return goal, self._approach_yaw, replace(lim, face_distance=np.inf, arrive_distance=arrive)

    def _crabbed(self, stance: Foothold, lim: StepLimits) -> np.ndarray:
        """The target turned by the crab estimate γ about the centre c the step starts from, c + R(γ) (g − c): facing
        it, the walk's direction (γ right of the heading) points at the target (``amputee_crab``)."""
        if not self._crab:
            return self.target
        c = self._step_centre(stance, lim)
        return c + rot(self._crab) @ (self.target - c)

    @staticmethod
    def _step_centre(stance: Foothold, lim: StepLimits) -> np.ndarray:
        """The centre a step from ``stance`` starts from: half the nominal width toward the swing side."""
        sgn = 1.0 if stance.side == "right" else -1.0
        return stance.xy + rot(stance.yaw) @ np.array([0.0, sgn * lim.width / 2])

    def _update_crab(self) -> None:
        """At the foot's landing: γ ← γ + k (wrap(ψ̄ − atan2(Δm)) − γ), Δm the feet's midpoint's travel since the
        foot's previous landing, ψ̄ the mean yaw over it, clipped to 0 … 0.6 rad toward the stump
        (``amputee_crab_gain``; travel under 5 cm is not used)."""
        mid, yaw = self._midpoint(), self._mean_yaw()
        last, self._crab_mid = self._crab_mid, (mid, yaw)
        if last is None or not self.p.amputee_crab_gain:
            return
        d = mid - last[0]
        if np.hypot(*d) < 0.05:
            return
        mean_yaw = last[1] + wrap(yaw - last[1]) / 2
        sgn = 1.0 if self.stump[0] == "right" else -1.0  # toward the stump: 0 … 0.6 rad (a catch step's travel says
        gamma = sgn * np.clip(sgn * wrap(mean_yaw - float(np.arctan2(d[1], d[0]))), 0.0, 0.6)  # nothing of the crab)
        self._crab += self.p.amputee_crab_gain * (gamma - self._crab)

    def _stance_zmp(self, feet, stance_side) -> np.ndarray:
        p = self.p
        if stance_side in self.stump:  # a point contact: the ZMP is the point
            return feet[stance_side][:2].copy()
        inward = -1.0 if stance_side == "left" else 1.0  # toward the other foot, in the stance foot's frame
        return feet[stance_side][:2] + rot(feet[stance_side][3]) @ np.array([p.zmp_forward, inward * p.zmp_inward])

    def _plan(self, first_swing: str, t_first_lift: float, zmp_now: np.ndarray, t_now: float,
              first: gait.Step | None = None, quick: int = 0) -> None:
        """Footsteps from the current feet to the target, laid out in time from ``t_first_lift``.

        ``first`` fixes the first step (a re-aimed recovery step); ``quick`` steps after it use the recovery timing.
        """
        p, tm, lim = self.p, self.p.timing, self.p.limits
        if p.turn_limits_moving is not None and self.state is not None and \
                np.hypot(*self.state.com_velocity[:2]) > p.turn_moving_speed:  # turning while walking: less
            lim = replace(lim, max_turn_out=min(lim.max_turn_out, p.turn_limits_moving[0]),
                          max_turn_in=min(lim.max_turn_in, p.turn_limits_moving[1]))
        self._planned_target = self.target.copy()
        feet = {s: self.feet[s].copy() for s in SIDES}
        normals = {s: self._ground_normal(s) for s in SIDES}
        stance_side = other(first_swing)
        steps, t = [], t_first_lift
        if first is not None:
            steps.append(first)
            feet[first.side] = first.end.copy()
            if first.normal_end is not None:
                normals[first.side] = first.normal_end.copy()
            stance_side = first.side
            t = first.t_land + self._ds_after(first.side, quick > 0, p.recover_ds_time if quick else tm.ds_time)
        quick_lim = lim  # the quick steps after a catch turn and advance no more than ``recover_max_*``
        if p.recover_max_turn:
            quick_lim = replace(quick_lim, max_turn_out=min(lim.max_turn_out, p.recover_max_turn[0]),
                                max_turn_in=min(lim.max_turn_in, p.recover_max_turn[1]))
        if p.recover_max_forward is not None:
            quick_lim = replace(quick_lim, max_forward=min(lim.max_forward, p.recover_max_forward))
        arrived_once = False
        horizon = t_now + self.p.preview_time + 1.0
        for k in range(60):
            lim_k = quick_lim if quick > 0 else lim
            if p.max_lead_increase is not None and first is None and (k or self.mode == "walk"):  # speeding up
                lead = self._lead(feet, stance_side)
                lim_k = replace(lim_k, max_forward=min(lim_k.max_forward, max(lead, 0.0) + p.max_lead_increase))
            if p.slope_max_forward is not None and normals[stance_side][2] < np.cos(p.sole_admittance_deadband):
                lim_k = replace(lim_k, max_forward=min(lim_k.max_forward, p.slope_max_forward))  # shorter on a slope
            hold = self._foothold_of(feet, stance_side)
            nxt, arrived = next_footstep(hold, *self._goal(hold, lim_k))
            swing = nxt.side
            start = feet[swing].copy()
            n = normals[stance_side]  # the ground is taken to continue in the stance foot's plane
            end = np.array([nxt.x, nxt.y, plane_height(feet[stance_side], n, nxt.x, nxt.y), nxt.yaw])
            travel, turn = np.hypot(*(end[:2] - start[:2])), abs(wrap(end[3] - start[3]))
            if arrived and arrived_once and travel < p.final_skip_travel and turn < p.final_skip_turn:
                # the closing step would hardly move the foot: stand as they are (the plan counts as ending where
                # it would have, so that the replanning at touchdowns (``final_planned``) is as before)
                t += (p.recover_ss_time + p.recover_ds_time) if quick > 0 else (tm.ss_time + tm.ds_time)
                arrived_once = True
                break
            zmp = self._stance_zmp(feet, stance_side)
            fast = quick > 0
            quick -= 1
            ss, ds = (p.recover_ss_time, p.recover_ds_time) if fast else (tm.ss_time, tm.ds_time)
            if stance_side in self.stump:  # on a point the CoM cannot be held: a short single support
                ss = min(ss, p.amputee_stump_ss_time)
            elif p.short_step_ss_time and not fast and travel < p.short_step_travel and turn > p.short_step_turn:
                ss = p.short_step_ss_time  # a step turning in place: no momentum to catch, the swing is short
            elif p.turn_step_ss_time and not fast and turn > p.short_step_turn:
                ss = min(ss, p.turn_step_ss_time)  # a step turning while it travels
            if p.closing_ss_time is not None and not fast and arrived and arrived_once and not self.stump:
                ss = p.closing_ss_time  # the closing step: the CoM already brakes over the stance foot
            if p.slope_ss_time is not None and not fast and normals[stance_side][2] < np.cos(p.slope_tilt):
                ss = p.slope_ss_time  # a step from a sole on a slope
            zmp_end = None
            if self.stump and stance_side not in self.stump:  # heel to toe on the foot
                zmp, zmp_end = self._foot_zmp_roll(zmp, feet[stance_side][3])
            ds_end = None
            if stance_side in self.stump and p.amputee_ds_reach < 1.0 and self.foot_sides:
                f = self.foot_sides[0]  # from the foot's stance ZMP at its end (the roll's toe end)
                z_f, z_toe = self._foot_zmp_roll(self._stance_zmp(feet, f), feet[f][3])
                z_f = z_f if z_toe is None else z_toe
                ds_end = z_f + p.amputee_ds_reach * (zmp - z_f)
            steps.append(gait.Step(swing, start, end, zmp, t, t + ss, normal_start=normals[swing].copy(), normal_end=n.copy(),
                                   stance_end=zmp_end, ds_end=ds_end))
            feet[swing] = end
            normals[swing] = n
            stance_side = swing
            t += ss + self._ds_after(swing, fast, ds)
            if self._rest_near(feet):  # the amputee's stop: the step that brings the resting point near the target
                arrived_once = True
                break
            if arrived and self._stopping():  # (the planner's feet-together test is not the stop's)
                arrived = False
            if arrived:  # on the amputee's approach the stump's step beside the foot ends the walk (the foot's ankle
                # stops it; the foot's last landing is the capture's)
                if arrived_once or (swing in self.stump and self._approach_yaw is not None):
                    break
                arrived_once = True
            else:
                arrived_once = False
            if t > horizon + 5.0:  # the rest is replanned at later touchdowns
                break
        self.final_planned = arrived_once and len(steps) > 0 and t <= horizon + 5.0
        self.steps = steps
        self.knots = gait.zmp_knots(t_now, zmp_now, steps, self._rest_zmp(feet), tm.end_time)

    @staticmethod
    def _lead(feet, side) -> float:
        """How far the foot on ``side`` leads the other foot along its own heading."""
        f, g = feet[side], feet[other(side)]
        return float(rot(f[3])[:, 0] @ (f[:2] - g[:2]))

    def _foot_zmp_roll(self, zmp, yaw: float) -> tuple[np.ndarray, np.ndarray | None]:
        """An amputee's foot stance ZMP from heel to toe, (start, end): from ``amputee_zmp_roll`` behind to as far
        ahead of the point ``amputee_zmp_roll_centre`` ahead of the stance ZMP ``zmp`` (no roll: (zmp, None))."""
        p = self.p
        if not p.amputee_zmp_roll:
            return zmp, None
        roll = rot(yaw) @ np.array([p.amputee_zmp_roll, 0.0])
        mid = zmp + rot(yaw) @ np.array([p.amputee_zmp_roll_centre, 0.0])
        return mid - roll, mid + roll

    def _ds_after(self, landed: str, fast: bool, ds: float) -> float:
        """The double support after ``landed`` touches down: an amputee's foot, whose ankle takes the weight at once,
        has ``amputee_foot_ds_time`` (the stump lifting sooner) except in recovery steps; otherwise ``ds``."""
        p = self.p
        if self.stump and landed in self.foot_sides and not fast and p.amputee_foot_ds_time is not None:
            return p.amputee_foot_ds_time
        return ds

    @staticmethod
    def _foothold_of(feet, side) -> Foothold:
        f = feet[side]
        return Foothold(side, float(f[0]), float(f[1]), float(f[3]))

    def _begin_walking(self) -> None:
        mid, yaw = self._midpoint(), self._mean_yaw()
        local = rot(yaw).T @ (self.target - mid)
        lim = self.p.limits
        turn = np.arctan2(local[1], local[0]) if np.hypot(*local) > lim.face_distance else \
            (0.0 if self.heading is None else wrap(self.heading - yaw))
        first = "left" if (turn > 0.05 or (abs(turn) <= 0.05 and local[1] > 0.05)) else "right"
        if self.stump and self.p.amputee_capture and (self.p.amputee_start_stump or abs(turn) <= 0.05 and
                                                      np.hypot(*local) > lim.face_distance):
            first = self.stump[0]  # straight ahead an amputee starts on the foot (its ankle), the stump swinging
        zmp_now = gait.sample(self.knots, np.array([self.time]))[0]
        self._plan(first, self.time + self.p.timing.start_time, zmp_now, self.time)
        self.mode = "walk"

    def _measured_foot(self, side: str) -> np.ndarray:
        pos, R = self.state.soles[side]
        return np.array([pos[0], pos[1], pos[2], np.arctan2(R[1, 0], R[0, 0])])

    def _ground_normal(self, side: str) -> np.ndarray:
        """The ground normal that planning assumes under a foot: its adopted one, or with ``sole_admittance_plan`` the
        normal of its commanded sole (the adopted ground turned by the sole admittance)."""
        p = self.p
        if not (p.sole_admittance and p.sole_admittance_plan) or side in self.stump:
            return self.normal[side].copy()
        r, q = self.sole_tilt[side]
        return (self._ground_frame(side) @ rpy_matrix(r, q, 0.0))[:, 2].copy()

    def _ground_frame(self, side: str) -> np.ndarray:
        """The planted foot's frame on its adopted ground: the ground's tilt after the foot's yaw."""
        return tilt_matrix(self.normal[side]) @ yaw_matrix(self.feet[side][3])

    def _touchdown(self, step: gait.Step, replan: bool = True) -> None:
        # the plan lives in the estimator's frame: both feet where leg odometry puts them now (the landed foot's
        # real landing error, the stance foot's slip), so the CoM reference and its estimate compare like with like
        if self.p.measured_feet:
            for s in SIDES:
                self.feet[s] = self._measured_foot(s)
        else:
            self.feet[step.side] = step.end.copy()
        if self.p.sole_admittance and self.p.sole_admittance_plan and step.normal_end is not None and \
                step.side in self.foot_sides:  # the landed sole stays at the attitude it swung to
            R = self._ground_frame(step.side).T @ tilt_matrix(step.normal_end) @ yaw_matrix(self.feet[step.side][3])
            self.sole_tilt[step.side] = pin.rpy.matrixToRpy(R)[:2]
        self.steps_taken += 1
        if self.stump and step.side in self.foot_sides and (self.p.amputee_crab or self.p.amputee_crab_gain):
            self._update_crab()
        self.steps.pop(0)
        if self.stump and step.side in self.foot_sides and self._rest_near(self.feet):
            self.steps = []  # stand on the feet as they are
            zmp_now = gait.sample(self.knots, np.array([self.time]))[0]
            self.knots = gait.zmp_knots(self.time, zmp_now, [], self._rest_zmp(self.feet), self.p.timing.end_time)
            self.final_planned = True
            return
        self.quick_left = max(0, self.quick_left - 1)
        if not self.steps or not replan:
            return
        # the amputee's approach is re-planned at every landing but the last (the stump closing beside the foot)
        approach = self.stump and self._approach_yaw is not None and len(self.steps) > 1
        t_lift = self._lift_after_landing(step)
        if not self.final_planned or self._target_moved() or self.quick_left or approach or \
                t_lift < self.steps[0].t_lift:
            zmp_now = gait.sample(self.knots, np.array([self.time]))[0]
            self._plan(self.steps[0].side, t_lift, zmp_now, self.time, quick=self.quick_left)

    def _lift_after_landing(self, step: gait.Step) -> float:
        """The next swing's lift after ``step`` landed: as planned, or with ``recover_ds_land_lead`` no later than
        ``recover_ds_land_time`` from now while the estimated DCM leads the landed sole along its heading (backward for
        a swing that moved back) by more than that lead: the ZMP goes onto the new stance foot at once rather than
        letting the DCM run on over the old one."""
        p, nxt = self.p, self.steps[0]
        if p.recover_ds_land_lead is None or step.side not in self.foot_sides or self.state is None or \
                nxt.t_lift <= self.time or (p.recover_ds_land_catch_only and not self.quick_left):
            return nxt.t_lift
        w = np.sqrt(GRAVITY / self.com_height)
        f = self.feet[step.side]
        R = rot(f[3])
        back = (R.T @ (step.end[:2] - step.start[:2]))[0] < 0  # a swing moving back: the lead is backward
        lead = (R.T @ (self._dcm(self.state, w, momentum=p.recover_momentum) - f[:2]))[0] * (-1.0 if back else 1.0)
        if lead <= p.recover_ds_land_lead:
            return nxt.t_lift
        return min(nxt.t_lift, self.time + p.recover_ds_land_time)

    def _stopping(self) -> bool:
        """An amputee's approach whose end is the stop on the resting point (``amputee_stop_radius``)."""
        return bool(self.stump) and self.p.amputee_stop_radius is not None and self._approach_yaw is not None

    def _rest_near(self, feet) -> bool:
        """The amputee's stop (``amputee_stop_radius``): on the approach, the resting point of ``feet`` (where the CoM,
        and the pelvis over it, will stand: :meth:`_rest_zmp`) within the radius of the target and the foot within
        ``amputee_stop_stagger`` of the stump along its yaw (not while recovering)."""
        p = self.p
        if not self._stopping() or not self.foot_sides or self._catching:
            return False
        f = feet[self.foot_sides[0]]
        stagger = (rot(f[3]).T @ (feet[self.stump[0]][:2] - f[:2]))[0]
        return bool(np.hypot(*(self.target - self._rest_zmp(feet))) < p.amputee_stop_radius and
                    abs(stagger) <= p.amputee_stop_stagger)

    def _recover(self, prop, st, w: float, reset: bool = True) -> None:
        """Capture-point step adjustment: re-aim the swing (or next) step at the DCM's touchdown position.

        The CoM reference restarts from the estimated CoM state. With the stance ZMP u held until the touchdown in T
        the DCM goes to ξ_T = u + (ξ − u) e^{ωT}; the step lands at ξ_T − b, with b the nominal plan's DCM offset from
        that foothold (its reference DCM at the nominal touchdown less the nominal foothold), clipped to what the leg
        reaches without crossing the stance leg. Later steps are re-planned from the new foothold with short timing.
        """
        p, t = self.p, self.time
        step = self.steps[0]
        if step.t_land - t < 0.12:  # too late to re-aim this one: the next replanning catches it
            return
        stance = other(step.side)
        u = step.stance if step.stance_end is None else (np.asarray(step.stance) + step.stance_end) / 2
        if p.recover_cop_weight:
            cop = self._measured_cop(prop, st, stance)
            if cop is not None:
                u = u + p.recover_cop_weight * (cop - u)
        f = self.feet[stance]
        R = rot(f[3])
        T = min(step.t_land - t, max(p.recover_swing_left, step.t_lift - t + p.recover_ss_time * 0.6))
        xi = self._dcm(st, w, momentum=p.recover_momentum)
        xi_ref = self._reference_dcm(w)
        xi_T = u + (xi - u) * np.exp(p.recover_capture_omega * w * T)
        # the nominal DCM offset of the planned step (its length and width, the recovery timing that follows)
        nominal = R.T @ (step.end[:2] - f[:2])
        sgn = 1.0 if step.side == "left" else -1.0
        b = dcm_offset(float(nominal[0]), abs(float(nominal[1])), w, p.recover_ss_time + p.recover_ds_time, sgn)
        target = xi_T - rot(step.end[3]) @ b
        if p.recover_share != 1.0:  # the catch takes this share of its move off the planned foothold
            target = step.end[:2] + p.recover_share * (target - step.end[:2])
        if p.recover_min_lead:  # ξ_T leads the foothold by at least d along the stance heading
            e = R[:, 0]
            target = target - max(0.0, p.recover_min_lead - e @ (xi_T - target)) * e
        local = R.T @ (target - f[:2])
        local[0] = np.clip(local[0], -p.reach_backward, p.reach_forward)
        local[1] = sgn * np.clip(sgn * local[1], p.reach_width_min, p.reach_width_max)
        end = step.end.copy()
        end[:2] = f[:2] + rot(f[3]) @ local
        if p.recover_clip_turn and p.recover_max_turn:  # the catch turns no more than ``recover_max_turn``
            d = wrap(end[3] - f[3])
            lim = p.recover_max_turn[0] if d * sgn >= 0 else p.recover_max_turn[1]
            end[3] = f[3] + float(np.clip(d, -lim, lim))
        n = self._ground_normal(stance)  # on a slope the re-aimed foothold's height is on the stance foot's plane
        if n[2] < 1.0:
            end[2] = plane_height(f, n, end[0], end[1])
        self.last_recovery = dict(t=t, side=step.side, T=T, err=(xi - xi_ref).round(3), nominal=step.end[:2].round(3),
                                  new=end[:2].round(3), reset=reset, xi=xi.round(3), u=np.round(u, 3),
                                  xi_T=xi_T.round(3))
        if reset:
            self.pc.reset(st.com[:2], st.com_velocity[:2])
            self.err_f[:] = 0.0
        new = gait.retarget(step, t, end, t + T, p.timing.swing_height, p.timing.lift_fraction)
        if self._released is step:
            self._released = new
        self._reaimed = new
        self.recoveries += 1
        self.quick_left = p.recover_steps + 1
        zmp_now = gait.sample(self.knots, np.array([t]))[0]
        self._plan(step.side, new.t_lift, zmp_now, t, first=new, quick=p.recover_steps)

    def _measured_cop(self, prop, st, side: str) -> np.ndarray | None:
        """A loaded sole's measured CoP (foot F/T, clipped to the sole) in the world's horizontal plane, else None."""
        if side not in prop.foot_force or st.load.get(side, 0.0) < self.p.sole_admittance_load:
            return None
        local = np.clip(sole_cop(prop.foot_force[side], prop.foot_torque[side]), SOLE_MIN, SOLE_MAX)
        pos, R = st.soles[side]
        return (np.asarray(pos, float) + R @ np.array([local[0], local[1], 0.0]))[:2]

    def _plan_dcm(self, t0: float, w: float) -> np.ndarray:
        """The DCM of the current ZMP plan at ``t0``: ξ(t0) = ω ∫ e^{−ω(s−t0)} z(s) ds (the bounded solution)."""
        ts = t0 + self.p.preview_dt * np.arange(int(4.0 / self.p.preview_dt))
        k = np.exp(-w * (ts - t0))
        return (k[:, None] * gait.sample(self.knots, ts)).sum(0) / k.sum()

    def _reference_dcm(self, w: float) -> np.ndarray:
        """The CoM reference's DCM, c_ref + ċ_ref/ω (the preview controller's state)."""
        return self.pc.x[0] + self.pc.x[1] / w

    @property
    def _catching(self) -> bool:
        """A catch is under way: the DCM error has not settled, or quick steps after a catch are still to come."""
        return bool(self.recovering or self.quick_left)

    def _feedback_dcm(self, st, w: float) -> np.ndarray:
        """The DCM that the feedback on the commanded CoM compares with the reference: momentum-corrected
        (``dcm_feedback_momentum``) while no catch is under way, else the plain ξ = c + ċ/ω."""
        return self._dcm(st, w, momentum=self.p.dcm_feedback_momentum and not self._catching)

    def _dcm(self, st, w: float, momentum: bool) -> np.ndarray:
        """The estimated DCM ξ = c + ċ/ω; with ``momentum`` the CoM velocity that the centroidal angular momentum L
        borrows is given back, ξ + (L_y, −L_x) / (m h ω) (L from the estimator's last configuration and velocity)."""
        xi = st.com[:2] + st.com_velocity[:2] / w
        if not momentum:
            return xi
        L = self.est.angular_momentum()
        return xi + np.array([L[1], -L[0]]) / (self.kin.mass * self.com_height * w)

    def _amputee_capture(self, st) -> None:
        """The foot swings with the stump the only support: re-aim it at the capture point (``amputee_capture``)."""
        p, t = self.p, self.time
        step = self.steps[0]
        T = step.t_land - t
        if T < p.amputee_capture_stop:
            return
        w = np.sqrt(GRAVITY / self.com_height)
        stance = other(step.side)
        u = st.soles[stance][0][:2]  # the stump's contact point now (it rolls)
        f = self.feet[stance]
        xi = self._dcm(st, w, momentum=p.amputee_capture_momentum)
        target = u + (xi - u) * np.exp(p.amputee_capture_omega * w * T) - (self._plan_dcm(step.t_land, w) - step.end[:2])
        R = rot(f[3])
        sgn = 1.0 if step.side == "left" else -1.0
        if p.amputee_capture_sagittal != 1.0:  # part of the way along the stump's heading
            hold = self._foothold(stance)
            nominal = next_footstep(hold, *self._goal(hold, p.limits))[0].xy
            target = nominal + R @ (np.array([p.amputee_capture_sagittal, 1.0]) * (R.T @ (target - nominal)))
        local = R.T @ (target - f[:2])
        local[0] = np.clip(local[0], -p.reach_backward, p.reach_forward)
        local[1] = sgn * np.clip(sgn * local[1], p.reach_width_min, p.reach_width_max)
        end = step.end.copy()
        end[:2] = f[:2] + R @ local
        new = replace(step, end=end)  # the same swing (its lift and height profile), its foothold moved
        if self._released is step:
            self._released = new
        zmp_now = gait.sample(self.knots, np.array([t]))[0]
        self._plan(step.side, new.t_lift, zmp_now, t, first=new, quick=0)

    def _slope_limit(self, st) -> None:
        """A step planned before its stance sole conformed to a slope (``slope_limit_phase``): before that phase of
        its swing, with the stance sole believed tilted beyond ``slope_tilt``, a foothold more than
        ``slope_max_forward`` ahead of it (its frame, x) comes back to that, its height on the stance plane. Not yet
        moving horizontally (phase ≤ the lift fraction: minimum jerk, no horizontal velocity) the step keeps its lift
        and only its foothold changes; later it is re-targeted from where the foot is (:func:`.gait.retarget`),
        landing when planned. The steps after it are re-planned (from the slope: ``slope_max_forward`` as well)."""
        p, t = self.p, self.time
        step = self.steps[0]
        stance = other(step.side)
        if step is self._reaimed or step is self._blocked or step.side not in self.foot_sides or \
                stance not in self.foot_sides or not st.contact.get(stance):
            return
        phase = (t - step.t_lift) / (step.t_land - step.t_lift)
        n = self._ground_normal(stance)
        if phase > p.slope_limit_phase or n[2] >= np.cos(p.slope_tilt):
            return
        f = self.feet[stance]
        R = rot(f[3])
        local = R.T @ (step.end[:2] - f[:2])
        if local[0] <= p.slope_max_forward + 0.01:
            return
        local[0] = p.slope_max_forward
        end = step.end.copy()
        end[:2] = f[:2] + R @ local
        end[2] = plane_height(f, n, end[0], end[1])
        if phase <= p.timing.lift_fraction:  # (minimum jerk: no horizontal motion yet)
            new = replace(step, end=end, normal_end=n.copy())
        else:
            new = gait.retarget(step, t, end, step.t_land, p.timing.swing_height, p.timing.lift_fraction)
            new.normal_end = n.copy()
        if self._released is step:
            self._released = new
        self.slope_limits += 1
        zmp_now = gait.sample(self.knots, np.array([t]))[0]
        self._plan(step.side, new.t_lift, zmp_now, t, first=new, quick=self.quick_left)

    def _swing_blocked(self, step: gait.Step) -> None:
        """The swing foot's F/T feels a horizontal push mid-swing (it ran into something): it lands where it is now
        within ``swing_block_land_time`` instead of shoving on, and the steps after it are re-planned from there."""
        p, t = self.p, self.time
        here = gait.swing_pose(step, t, p.timing.swing_height, p.timing.lift_fraction, self._yaw_fraction(step))
        end = step.end.copy()
        end[:2] = here[:2]
        t_land = t + p.swing_block_land_time
        if p.swing_block_no_later:
            t_land = min(t_land, max(step.t_land, t + 0.12))
        new = gait.retarget(step, t, end, t_land, p.timing.swing_height, p.timing.lift_fraction)
        if self._released is step:
            self._released = new
        self._blocked = new
        self.blocked_swings += 1
        zmp_now = gait.sample(self.knots, np.array([t]))[0]
        self._plan(step.side, new.t_lift, zmp_now, t, first=new, quick=self.quick_left)

    def _shift_timeline(self, shift: float) -> None:
        """Steps after the current one move by ``shift`` in time; the ZMP reference is rebuilt on their footholds."""
        for later in self.steps[1:]:
            later.t_lift += shift
            later.t_land += shift
        feet = {s: self.feet[s].copy() for s in SIDES}
        for later in self.steps:
            feet[later.side] = later.end
        zmp_now = gait.sample(self.knots, np.array([self.time]))[0]
        self.knots = gait.zmp_knots(self.time, zmp_now, self.steps, self._rest_zmp(feet), self.p.timing.end_time)

    def _early_touchdown(self, step: gait.Step) -> None:
        """The swing foot's F/T reports contact before the planned landing: the step ends now and the rest of the
        timeline moves earlier by as much (re-planned from the measured feet as at any touchdown)."""
        shift = step.t_land - self.time
        if np.hypot(*(step.end[:2] - step.start[:2])) < self.p.early_touchdown_shift_min_travel:
            shift = 0.0  # the foot is down; the next lift keeps its time
        step.t_land = self.time
        self.early_touchdowns += 1
        self._shift_timeline(-shift)
        knots_before = self.knots
        self._touchdown(step)
        if self.knots is knots_before and self.steps:  # not re-planned: the same footholds, earlier
            self._shift_timeline(0.0)

    def _target_moved(self) -> bool:
        return self._planned_target is None or np.hypot(*(self._planned_target - self.target)) > 1e-6

    # -- the 25 Hz tick ------------------------------------------------------------------------------------------
    def _swinging(self) -> gait.Step | None:
        return self.steps[0] if (self.steps and self.steps[0].t_lift <= self.time < self.steps[0].t_land) else None

    def expected_contact(self) -> dict | None:
        """The contacts this tick's plan predicts (side -> in contact), for the base-state belief; None: standing."""
        swinging = self._swinging()
        if swinging is None:
            return None
        return {other(swinging.side): True,
                swinging.side: self.time > swinging.t_lift + 0.6 * (swinging.t_land - swinging.t_lift)}

    def update(self, prop) -> JointCommand:
        """One tick with its own belief update: :meth:`act` on ``self.est``'s base state."""
        first = None if self.initialised else self.est.initialise(prop, self.start[:2])
        return self.act(prop, self.est.update(prop, self.expected_contact()), first)

    def act(self, prop, st, first=None) -> JointCommand:
        """One 25 Hz tick of the policy on the base-state belief ``st`` (``first``: the belief's initial state, on
        the first tick); returns the descending command to the joint level."""
        if not self.initialised:
            self._init(prop, st if first is None else first)
        p = self.p
        swinging = self._swinging()
        self.state = st
        for s in self.stump:  # the stump's first touchdown from the start pose: its foothold is where it landed
            if s not in self._stump_down and st.contact.get(s) and self.mode == "stand":
                self._stump_down.add(s)
                self.feet[s] = self._measured_foot(s)
                zmp_now = gait.sample(self.knots, np.array([self.time]))[0]
                self.knots = gait.zmp_knots(self.time, zmp_now, [], self._rest_zmp(self.feet), self.p.timing.start_time)
        if swinging is not None:
            if not st.contact.get(swinging.side):
                self._released = swinging  # the swing foot has left the ground
            if p.early_touchdown and self._released is swinging and st.contact.get(swinging.side) and \
                    self.time > swinging.t_lift + p.early_touchdown_phase * (swinging.t_land - swinging.t_lift) and \
                    swinging.t_land - self.time > 0.02:
                self._early_touchdown(swinging)
            elif p.swing_block_force and self._released is swinging and swinging.side in prop.foot_force and \
                    swinging is not self._blocked and self.steps and self.steps[0] is swinging:
                phase = (self.time - swinging.t_lift) / (swinging.t_land - swinging.t_lift)
                if self._swing_push(swinging, prop.foot_force[swinging.side]) > p.swing_block_force and \
                        0.15 < phase < 0.85:
                    self._swing_blocked(swinging)
        if self.mode == "stand" and self._wants_to_walk() and len(self._stump_down) == len(self.stump):
            self._begin_walking()
        if p.sole_admittance:
            self._sole_admittance(prop, st, swinging)
            if p.sole_admittance_plan and swinging is not None and swinging.side in self.foot_sides and \
                    swinging is not self._blocked and st.contact.get(other(swinging.side)) and \
                    self.time < swinging.t_lift + 0.6 * (swinging.t_land - swinging.t_lift):
                # until its descent the swing's foothold follows the stance sole's plane as that sole conforms, and
                # a foothold height chained from an older plan (made on the ramp) is corrected; mm of odometry drift on
                # level ground leave the plan as it was
                stance = other(swinging.side)
                n, f = self._ground_normal(stance), self.feet[stance]
                level = np.cos(p.sole_admittance_deadband)
                z = plane_height(f, n, swinging.end[0], swinging.end[1])
                if n[2] < level or (swinging.normal_end is not None and swinging.normal_end[2] < level) or \
                        abs(z - swinging.end[2]) > p.sole_plan_height_tolerance:
                    swinging.end[2] = z
                    swinging.normal_end = n
        if p.slope_limit_phase is not None and p.slope_max_forward is not None and self.mode == "walk" and self.steps:
            self._slope_limit(st)
        captured = self.stump and p.amputee_capture and self.mode == "walk" and self.steps and \
            self.steps[0].side in self.foot_sides  # the foot's step off the stump: placed by the capture alone
        if captured and self.steps[0].t_lift <= self.time:
            self._amputee_capture(st)
        self._observe_impulse(prop, st)
        if p.recover and self.mode == "walk" and self.steps and not captured:
            w = np.sqrt(GRAVITY / self.com_height)
            err = self._dcm(st, w, momentum=p.recover_trigger_momentum) - self._reference_dcm(w)
            self.err_f += p.recover_filter * (err - self.err_f)
            lateral = p.recover_threshold if p.recover_threshold_lateral is None else p.recover_threshold_lateral
            local = rot(self._mean_yaw()).T @ self.err_f  # sagittal, lateral
            size = np.hypot(local[0], local[1] * p.recover_threshold / lateral)  # on the sagittal threshold's scale
            fresh = p.recover_blank and any(0 < self.est.contact_age[f] <= p.recover_blank for f in self.foot_sides)
            again = p.recover_again_time is not None and self.steps[0] is self._reaimed and \
                self.steps[0].t_land - self.time < p.recover_again_time  # re-aimed already, landing soon
            if size > p.recover_threshold and not fresh and not self._push_growing():
                if not again:  # (a swing re-aimed already and landing soon counts as too late, as in ``_recover``)
                    self._recover(prop, st, w, reset=not self.recovering)
                self.recovering = True
            elif size < 0.5 * p.recover_threshold:
                self.recovering = False
        # the CoM reference: preview samples over this tick
        n_sub = int(round(p.period / p.preview_dt))
        times = self.time + p.preview_dt * (1 + np.arange(self.pc.horizon + n_sub))
        ref = gait.sample(self.knots, times)
        for k in range(n_sub):
            self.pc.advance(ref[k:])
        self.time += p.period
        # step events at the end of this tick
        while self.steps and self.steps[0].t_land <= self.time + 1e-9:
            step = self.steps[0]
            self._touchdown(step)
        if self.mode == "walk" and not self.steps and self.time >= self.knots[-2, 0]:
            self.mode = "stand"
        self.c = self.pc.com
        return self._command(prop, self.state)

    def _push_growing(self) -> bool:
        """A push is still under way (``recover_push_wait``): the observed impulse grew this tick, first seen at most
        ``recover_push_wait`` s ago; the step is re-aimed once it is over, on the DCM that the whole push left."""
        return bool(self.p.recover_push_wait) and self.impulse.growing(self.time, self.p.recover_push_wait)

    def _observe_impulse(self, prop, st) -> None:
        """Feed the external-impulse observer (``recover_push_wait``): the ground reaction is the feet's F/T rotated to
        the world by the soles' attitude (the sensor reads the foot's force on the ground, hence the sign); legs
        without a sensor (a stump) leave it blind, so it is off for an amputee."""
        p = self.p
        if not p.recover_push_wait or self.stump:
            return
        force = np.zeros(2)
        for s, f in prop.foot_force.items():
            force -= (st.soles[s][1] @ np.asarray(f, float))[:2]
        self.impulse.update(self.time, st.com_velocity, force)

    # -- set points ------------------------------------------------------------------------------------------
    def _command(self, prop, st) -> JointCommand:
        p, t = self.p, self.time
        soles = {}
        yaws = []
        swing = self.steps[0] if (self.steps and self.steps[0].t_lift < t < self.steps[0].t_land) else None
        for s in self.sides:
            if swing is not None and s == swing.side:
                pose = gait.swing_pose(swing, t, p.timing.swing_height, p.timing.lift_fraction,
                                        self._yaw_fraction(swing))
                phase = min(max((t - swing.t_lift) / (swing.t_land - swing.t_lift), 0.0), 1.0)
                n0 = swing.normal_start if swing.normal_start is not None else np.array([0.0, 0.0, 1.0])
                n1 = swing.normal_end if swing.normal_end is not None else np.array([0.0, 0.0, 1.0])
                normal = (1 - phase) * n0 + phase * n1
            else:
                pose = self.feet[s]
                normal = self.normal[s]
            R_sole = tilt_matrix(normal) @ yaw_matrix(pose[3])
            if p.sole_admittance and s in self.foot_sides:
                R_sole = R_sole @ rpy_matrix(self.sole_tilt[s][0], self.sole_tilt[s][1], 0.0)
            soles[s] = (pose[:3], R_sole)
            yaws.append(pose[3])
        if swing is not None and p.pelvis_yaw_lift is not None and not swing.airborne and len(yaws) == 2 and \
                self._turning(swing):
            yaws[self.sides.index(swing.side)] = gait.swing_yaw(swing, t, p.pelvis_yaw_lift)
        yaw = float(yaws[0] + wrap(yaws[1] - yaws[0]) / 2) if len(yaws) == 2 else float(yaws[0])
        ground = float((self.feet["left"][2] + self.feet["right"][2]) / 2)
        R_pelvis = yaw_matrix(yaw)
        if self.stump and p.amputee_roll_gain and st is not None:  # roll against the measured roll
            Rl = yaw_matrix(float(np.arctan2(st.R[1, 0], st.R[0, 0]))).T @ st.R
            R_pelvis = R_pelvis @ rpy_matrix(-p.amputee_roll_gain * float(np.arctan2(Rl[2, 1], Rl[2, 2])), 0.0, 0.0)
        com_cmd = self.c.copy()
        if p.dcm_gain:
            w = np.sqrt(GRAVITY / self.com_height)
            self.dcm_error = self._feedback_dcm(st, w) - self._reference_dcm(w)
            gain = p.amputee_dcm_gain if (self.stump and self.mode == "walk" and p.amputee_dcm_gain is not None) \
                else p.dcm_gain
            shift = gain * self.dcm_error
            n = np.hypot(*shift)
            com_cmd -= shift * min(1.0, p.dcm_feedback_max / max(n, 1e-9))
        height = self.pelvis_height
        if p.pelvis_drop_time > 0:  # lowered gradually from the initial height
            height += p.pelvis_drop * (1.0 - gait.minimum_jerk(t / p.pelvis_drop_time)[0])
        q = self.ik.solve(com_cmd, ground + height, R_pelvis, soles, self.q_fixed, self.fixed_idx)
        if swing is not None and p.swing_from_estimate and swing.side in self.foot_sides:
            # the swing leg reaches its target from where the pelvis really is (leg odometry + IMU), so stance-leg
            # compliance (a sagging hip) does not carry the landing off the plan
            self.leg_ik.q[:] = self.ik.q
            self.leg_ik.q[self.kin.leg_q[swing.side]] = self.leg_ik_q.get(swing.side, self.ik.q[self.kin.leg_q[swing.side]])
            q_leg = self.leg_ik.solve(st.pelvis, st.R, {swing.side: soles[swing.side]}, None, iterations=2)
            self.leg_ik_q[swing.side] = self.leg_ik.q[self.kin.leg_q[swing.side]].copy()
            idx = self.kin.leg_in_sim[swing.side]
            q[idx] = q_leg[idx]
        else:
            self.leg_ik_q = {}
        q_prev = self.q_set
        self.q_set = q
        dq = (q - q_prev) / p.period
        tau = self._feedforward(swing) if p.gravity_ff else np.zeros(len(self.joints))
        if swing is not None and p.swing_inertia_ff and swing.side in self.foot_sides:
            tau += p.swing_inertia_ff * self._swing_inertia(swing, t)
        kd = self.kd_swing[swing.side] if swing is not None else self.kd
        return JointCommand(q=q, dq=dq, tau=tau, kp=self.kp, kd=kd, period=p.period)

    def _turning(self, step: gait.Step) -> bool:
        """Whether ``step`` turns its foot more than ``short_step_turn`` (the turning terms act on such steps only)."""
        return abs(wrap(step.end[3] - step.start[3])) > self.p.short_step_turn

    def _yaw_fraction(self, step: gait.Step) -> float | None:
        """The swing foot's yaw window (``swing_yaw_lift``) for a turning step; None: its horizontal motion's."""
        return self.p.swing_yaw_lift if self.p.swing_yaw_lift is not None and self._turning(step) else None

    def _zmp_split(self, swing) -> tuple[dict, dict]:
        """The preview's ZMP split between the loaded feet: each foot's share of the weight and its centre of pressure
        (world x, y). In double support the share is where the ZMP lies between the feet; a swinging foot has none."""
        z = self.pc.zmp
        if swing is not None:
            stance = other(swing.side)
            return {stance: 1.0}, {stance: z}
        a, b = self.feet["left"][:2], self.feet["right"][:2]
        e = b - a
        s = float(min(max(np.dot(z - a, e) / max(np.dot(e, e), 1e-9), 0.0), 1.0))
        off = z - (a + s * e)
        return {"left": 1.0 - s, "right": s}, {"left": a + off, "right": b + off}

    def _sole_admittance(self, prop, st, swing) -> None:
        """Turn each loaded sole onto the ground it stands on (``sole_admittance``, :func:`.sole.admit_sole_tilt`);
        unloaded soles return level, and a swinging sole carries the attitude from its planned start to its landing.
        The measured tilt is the sole's attitude (IMU and encoders) against its planned ground."""
        p = self.p
        planned = self._zmp_split(swing)[1]
        for s in self.foot_sides:
            load = st.load.get(s, 0.0)
            if p.sole_admittance_plan and swing is not None and swing.side == s and not st.contact.get(s):
                self.sole_tilt[s][:] = 0.0
                continue
            if not st.contact.get(s) or load < p.sole_admittance_load or s not in prop.foot_force:
                self.sole_tilt[s] *= p.sole_admittance_release
                continue
            want = rot(self.feet[s][3]).T @ (planned.get(s, self.feet[s][:2]) - self.feet[s][:2])
            R = self._ground_frame(s).T @ st.soles[s][1]
            self.sole_tilt[s] = admit_sole_tilt(
                self.sole_tilt[s], sole_cop(prop.foot_force[s], prop.foot_torque[s]), want, load,
                pin.rpy.matrixToRpy(R)[:2], p.period, damping=p.sole_admittance, band=p.sole_admittance_band,
                deadband=p.sole_admittance_deadband, follow=p.sole_follow, follow_margin=p.sole_follow_margin,
                max_tilt=p.sole_admittance_max)

    def _swing_push(self, swing: gait.Step, force) -> float:
        """The horizontal force on a swinging foot that the blocked-swing test reads: the F/T's, less (with
        ``swing_block_inertia`` = m) the force m a its planned acceleration needs, |R(ψ) f_xy − m a_xy|."""
        f = np.asarray(force[:2], float)
        if self.p.swing_block_inertia:
            acc, pose = self._sole_acceleration(swing, self.time)
            f = rot(pose[3]) @ f - self.p.swing_block_inertia * acc[:2]
        return float(np.hypot(f[0], f[1]))

    def _sole_acceleration(self, swing: gait.Step, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The swing sole's planned acceleration (x, y, z, yaw) at ``t`` by central differences (h = 10 ms), and its
        planned pose then."""
        p, h = self.p, 0.01
        m_yaw = self._yaw_fraction(swing)
        poses = [gait.swing_pose(swing, t + k * h, p.timing.swing_height, p.timing.lift_fraction, m_yaw)
                 for k in (-1, 0, 1)]
        return (poses[2] - 2 * poses[1] + poses[0]) / h**2, poses[1]

    def _swing_inertia(self, swing: gait.Step, t: float) -> np.ndarray:
        """Torques M_ll q̈ on the swing leg's joints for the planned sole acceleration (pelvis taken as unaccelerated):
        q̈ = J_leg⁻¹ (a, α) with the sole acceleration from the swing trajectory by central differences."""
        p, kin, m, d = self.p, self.kin, self.kin.model, self.kin.data
        acc, _ = self._sole_acceleration(swing, t)
        q = self.leg_ik.q if p.swing_from_estimate else self.ik.q
        pin.computeJointJacobians(m, d, q)
        J = pin.getFrameJacobian(m, d, kin.sole[swing.side], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:, kin.leg_v[swing.side]]
        qdd = solve(J.T @ J + _SWING_DAMPING, J.T @ np.array([acc[0], acc[1], acc[2], 0.0, 0.0, acc[3]]))
        M = pin.crba(m, d, q)
        v = kin.leg_v[swing.side]
        tau_leg = M[np.ix_(v, v)] @ qdd
        out = np.zeros(len(self.joints))
        idx = kin.leg_in_sim[swing.side]
        out[idx[idx >= 0]] = tau_leg[idx >= 0]
        return out

    def _feedforward(self, swing) -> np.ndarray:
        """τ = g(q) − Σ J_sᵀ f_s for the planned contact wrenches, at the commanded configuration.

        The ground force is m(c̈, g) of the preview's CoM with its centre of pressure at the preview's ZMP; in double
        support it is shared by where that ZMP lies between the feet; a swinging foot carries nothing.
        """
        kin, m, d = self.kin, self.kin.model, self.kin.data
        q = self.ik.q
        g = pin.computeGeneralizedGravity(m, d, q)
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        acc = self.pc.x[2]
        share, cop = self._zmp_split(swing)
        force = kin.mass * np.array([acc[0], acc[1], GRAVITY])
        total = g.copy()
        for side, k in share.items():
            if k <= 0 or side not in self.sides:
                continue
            f = k * force
            if side in self.stump:  # a stump carries a force at its contact point, no moment
                total -= kin.contact_jacobian(d, side).T @ f
                continue
            origin = d.oMf[kin.sole[side]].translation
            r = np.array([cop[side][0] - origin[0], cop[side][1] - origin[1], 0.0])
            wrench = np.concatenate([f, cross3(r, f)])
            J = pin.getFrameJacobian(m, d, kin.sole[side], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            total -= J.T @ wrench
        return total[kin.v_index]
