"""The walking controller of the stability level (25 Hz): target → footsteps → ZMP preview → whole-body IK → set points.

Each tick it
1. estimates the base state from proprioception (IMU + leg kinematics + foot loads, :mod:`.estimator`);
2. (re)plans footsteps toward the target (:mod:`.footsteps`) at every touchdown and lays them on a timeline
   (:mod:`.gait`) whose ZMP reference is piecewise linear (held on the stance foot, moving in double support);
3. advances the cart-table ZMP preview controller (:mod:`.preview`) four 10 ms samples, giving the CoM reference;
   a DCM feedback term (estimate vs reference) shifts the commanded CoM, and the capture-point error moves the next
   foothold (clipped);
4. solves the whole-body IK (:mod:`.wbik`): the *real* multi-body CoM on the reference, both soles on their
   footholds or swing trajectory, the pelvis upright at its height with the gait's yaw;
5. returns joint set points for the end of the tick, their rate (the joint level ramps between ticks) and
   feedforward torques g(q) − Σ Jᵀf for the planned contact wrenches (the planned ZMP and CoM acceleration).

Because the joint impedance is stiff, the real CoM follows the commanded one: what the LIPM mismatch broke in a
pendulum-driven walker is absorbed by commanding the CoM, not the pelvis. It sees only the proprioception and its
target.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from aihgm.body.valkyrie_table import JOINTS, NOMINAL_POSE
from aihgm.components.impedance import default_gains
from aihgm.components.locomotion import gait
from aihgm.components.locomotion.estimator import BaseEstimator
from aihgm.components.locomotion.footsteps import Foothold, StepLimits, next_footstep, other, rot, wrap
from aihgm.components.locomotion.leg_ik import SIDES, LegIK, RobotKinematics, rpy_matrix, yaw_matrix
from aihgm.components.locomotion.preview import GRAVITY, PreviewController
from aihgm.components.locomotion.wbik import WholeBodyIK


@dataclass(frozen=True)
class WalkParams:
    period: float = 0.04  # s, the stability level's tick
    preview_dt: float = 0.01  # s, the preview controller's sample
    preview_time: float = 1.6  # s
    timing: gait.Timing = field(default_factory=gait.Timing)
    limits: StepLimits = field(default_factory=lambda: StepLimits(max_forward=0.30, max_turn_out=0.30))
    pelvis_drop: float = 0.0  # m below the initial standing height
    gravity_ff: bool = True
    dcm_gain: float = 0.5  # commanded CoM shift per m of DCM error (estimate − reference)
    step_gain: float = 0.0  # foothold shift per m of DCM error at the step's planning
    step_adjust_max: float = 0.15  # m
    ik_iterations: int = 2
    zmp_inward: float = 0.03  # m, single-support ZMP reference shifted from the sole centre toward the other foot
    zmp_forward: float = 0.0  # m, ... and forward
    swing_from_estimate: bool = True  # swing leg IK from the estimated pelvis pose
    measured_feet: bool = True  # re-anchor the footholds on the estimator's feet at each touchdown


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
        return np.clip(self.kp * (q_d - q_hat) + self.kd * (self.dq - dq_hat) + self.tau, -effort, effort)


def _pose(foot) -> np.ndarray:
    return np.array(foot, float)


class WalkingController:
    """Walks the pelvis to ``set_target(x, y, heading)`` and stands there; arms follow ``set_arms``."""

    def __init__(self, joints: tuple[str, ...], params: WalkParams = WalkParams(), start=(0.0, 0.0, 0.0),
                 arm_setpoints: dict | None = None):
        self.joints, self.p = tuple(joints), params
        self.kin = RobotKinematics(self.joints)
        self.sides = tuple(s for s in SIDES if np.all(self.kin.leg_in_sim[s] >= 0))
        self.ik = WholeBodyIK(self.kin, iterations=params.ik_iterations)
        self.leg_ik = LegIK(self.kin)
        self.leg_ik_q: dict = {}
        self.est = BaseEstimator(self.kin)
        self.start = start
        self.q_nominal = np.array([NOMINAL_POSE[n] for n in self.joints])
        self.q_set = self.q_nominal.copy()
        leg_names = {s + j for s in SIDES for j in ("HipYaw", "HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll")}
        self.fixed_idx = np.array([i for i, n in enumerate(self.joints) if n not in leg_names])
        self.arms: dict[str, float] = {}
        if arm_setpoints:
            self.set_arms(arm_setpoints)
        gains = default_gains(self.joints)
        self.kp, self.kd = gains.kp.copy(), gains.kd.copy()
        effort = {j.name: j.effort for j in JOINTS}
        self.effort = np.array([effort[n] for n in self.joints])
        self.target: np.ndarray | None = None
        self.heading: float | None = None
        self.initialised = False
        self.time = 0.0
        self.state = None
        self.steps_taken = 0
        self.steps: list[gait.Step] = []
        self.c = np.zeros(2)
        self._planned_target = None

    # -- commands from above ---------------------------------------------------------------------------------
    def set_target(self, x: float, y: float, heading: float | None = None) -> None:
        self.target = np.array([x, y], float)
        self.heading = None if heading is None else float(heading)

    def set_arms(self, setpoints: dict) -> None:
        for name, angle in setpoints.items():
            if name not in self.joints:
                raise KeyError(f"unknown joint {name!r}")
            self.arms[name] = float(angle)

    # -- state ---------------------------------------------------------------------------------------------------
    def _init(self, prop) -> None:
        st = self.est.initialise(prop, self.start[:2])
        self.feet = {}
        for s in SIDES:
            pos, R = st.soles[s]
            self.feet[s] = np.array([pos[0], pos[1], pos[2], np.arctan2(R[1, 0], R[0, 0])])
        self.ground = float(np.mean([self.feet[s][2] for s in SIDES]))
        self.pelvis_height = st.pelvis[2] - self.ground - self.p.pelvis_drop
        self.com_height = st.com[2] - self.ground - self.p.pelvis_drop
        self.pc = PreviewController(self.p.preview_dt, self.com_height, self.p.preview_time)
        self.pc.reset(st.com[:2])
        self.c = st.com[:2].copy()
        self.knots = gait.zmp_knots(0.0, st.com[:2], [], st.com[:2], 0.0)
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
        self.initialised = True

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
        far = np.hypot(*(self.target - self._midpoint())) > max(2 * lim.arrive_distance, 0.1)
        turn = self.heading is not None and abs(wrap(self.heading - self._mean_yaw())) > 2 * lim.arrive_heading
        return far or turn

    # -- planning ------------------------------------------------------------------------------------------------
    def _plan(self, first_swing: str, t_first_lift: float, zmp_now: np.ndarray, t_now: float) -> None:
        """Footsteps from the current feet to the target, laid out in time from ``t_first_lift``."""
        p, tm, lim = self.p, self.p.timing, self.p.limits
        self._planned_target = self.target.copy()
        feet = {s: self.feet[s].copy() for s in SIDES}
        stance_side = other(first_swing)
        steps, t = [], t_first_lift
        arrived_once = False
        horizon = t_now + self.p.preview_time + 1.0
        for _ in range(60):
            nxt, arrived = next_footstep(self._foothold_of(feet, stance_side), self.target, self.heading, lim)
            swing = nxt.side
            start = feet[swing].copy()
            end = np.array([nxt.x, nxt.y, feet[stance_side][2], nxt.yaw])
            inward = -1.0 if stance_side == "left" else 1.0  # toward the other foot, in the stance foot's frame
            zmp = feet[stance_side][:2] + rot(feet[stance_side][3]) @ np.array([p.zmp_forward, inward * p.zmp_inward])
            steps.append(gait.Step(swing, start, end, zmp, t, t + tm.ss_time))
            feet[swing] = end
            stance_side = swing
            t += tm.ss_time + tm.ds_time
            if arrived:
                if arrived_once:
                    break
                arrived_once = True
            else:
                arrived_once = False
            if t > horizon + 5.0:  # the rest is replanned at later touchdowns
                break
        self.final_planned = arrived_once and len(steps) > 0 and t <= horizon + 5.0
        self.steps = steps
        mid = (feet["left"][:2] + feet["right"][:2]) / 2
        self.knots = gait.zmp_knots(t_now, zmp_now, steps, mid, tm.end_time)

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
        zmp_now = gait.sample(self.knots, np.array([self.time]))[0]
        self._plan(first, self.time + self.p.timing.start_time, zmp_now, self.time)
        self.mode = "walk"

    def _measured_foot(self, side: str) -> np.ndarray:
        pos, R = self.state.soles[side]
        return np.array([pos[0], pos[1], pos[2], np.arctan2(R[1, 0], R[0, 0])])

    def _touchdown(self, step: gait.Step) -> None:
        # the plan lives in the estimator's frame: both feet where leg odometry puts them now (the landed foot's
        # real landing error, the stance foot's slip), so the CoM reference and its estimate compare like with like
        if self.p.measured_feet:
            for s in SIDES:
                self.feet[s] = self._measured_foot(s)
        else:
            self.feet[step.side] = step.end.copy()
        self.steps_taken += 1
        self.steps.pop(0)
        if not self.steps:
            return
        if not self.final_planned or self._target_moved():
            zmp_now = gait.sample(self.knots, np.array([self.time]))[0]
            self._plan(self.steps[0].side, self.steps[0].t_lift, zmp_now, self.time)

    def _target_moved(self) -> bool:
        return self._planned_target is None or np.hypot(*(self._planned_target - self.target)) > 1e-6

    # -- the 25 Hz tick ------------------------------------------------------------------------------------------
    def update(self, prop) -> JointCommand:
        if not self.initialised:
            self._init(prop)
        p = self.p
        expected = None
        swinging = self.steps[0] if (self.steps and self.steps[0].t_lift <= self.time < self.steps[0].t_land) else None
        if swinging is not None:
            expected = {other(swinging.side): True,
                        swinging.side: self.time > swinging.t_lift + 0.6 * (swinging.t_land - swinging.t_lift)}
        st = self.est.update(prop, expected)
        self.state = st
        if self.mode == "stand" and self._wants_to_walk():
            self._begin_walking()
        # the CoM reference: preview samples over this tick
        n_sub = int(round(p.period / p.preview_dt))
        times = self.time + p.preview_dt * (1 + np.arange(self.pc.horizon + n_sub))
        ref = gait.sample(self.knots, times)
        for k in range(n_sub):
            self.pc.advance(ref[k:])
        self.time += p.period
        # step events at the end of this tick
        while self.steps and self.steps[0].t_land <= self.time + 1e-9:
            self._touchdown(self.steps[0])
        if self.mode == "walk" and not self.steps and self.time >= self.knots[-2, 0]:
            self.mode = "stand"
        self.c = self.pc.com
        return self._command(prop, self.state)

    # -- set points ------------------------------------------------------------------------------------------
    def _command(self, prop, st) -> JointCommand:
        p, t = self.p, self.time
        soles = {}
        yaws = []
        swing = self.steps[0] if (self.steps and self.steps[0].t_lift < t < self.steps[0].t_land) else None
        for s in self.sides:
            if swing is not None and s == swing.side:
                pose = gait.swing_pose(swing, t, p.timing.swing_height, p.timing.lift_fraction)
            else:
                pose = self.feet[s]
            soles[s] = (pose[:3], yaw_matrix(pose[3]))
            yaws.append(pose[3])
        yaw = float(yaws[0] + wrap(yaws[1] - yaws[0]) / 2) if len(yaws) == 2 else float(yaws[0])
        ground = float(np.mean([self.feet[s][2] for s in SIDES]))
        R_pelvis = yaw_matrix(yaw)
        com_cmd = self.c.copy()
        if p.dcm_gain:
            w = np.sqrt(GRAVITY / self.com_height)
            xi_ref = self.pc.x[0] + self.pc.x[1] / w
            xi_est = st.com[:2] + st.com_velocity[:2] / w
            self.dcm_error = xi_est - xi_ref
            com_cmd -= p.dcm_gain * self.dcm_error
        q = self.ik.solve(com_cmd, ground + self.pelvis_height, R_pelvis, soles, self.q_fixed, self.fixed_idx)
        if swing is not None and p.swing_from_estimate and swing.side in self.sides:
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
        return JointCommand(q=q, dq=dq, tau=tau, kp=self.kp, kd=self.kd, period=p.period)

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
        z = self.pc.zmp
        acc = self.pc.x[2]
        if swing is not None:
            stance = other(swing.side)
            share = {stance: 1.0}
            cop = {stance: z}
        else:
            a, b = self.feet["left"][:2], self.feet["right"][:2]
            e = b - a
            s = float(np.clip(np.dot(z - a, e) / max(np.dot(e, e), 1e-9), 0.0, 1.0))
            share = {"left": 1.0 - s, "right": s}
            off = z - (a + s * e)
            cop = {"left": a + off, "right": b + off}
        force = kin.mass * np.array([acc[0], acc[1], GRAVITY])
        total = g.copy()
        for side, k in share.items():
            if k <= 0 or side not in self.sides:
                continue
            origin = d.oMf[kin.sole[side]].translation
            r = np.array([cop[side][0] - origin[0], cop[side][1] - origin[1], 0.0])
            f = k * force
            wrench = np.concatenate([f, np.cross(r, f)])
            J = pin.getFrameJacobian(m, d, kin.sole[side], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            total -= J.T @ wrench
        return total[kin.v_index]
