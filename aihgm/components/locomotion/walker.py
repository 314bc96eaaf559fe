"""The walking controller of the stability level (25 Hz): target → footsteps → DCM → swing → leg IK → set points.

Each tick it
1. estimates the base state (IMU + leg kinematics + foot loads, :mod:`.estimator`);
2. advances a reference LIPM whose state is pulled toward the estimate (``sync``), with the ZMP on the stance
   foot in single support and, in double support, z = ξ + k(ξ − ξ_goal) clipped to the support polygon;
3. in single support re-places the swing foot where it captures the predicted DCM (u = ξ(T) − b, :mod:`.com_plan`),
   the nominal step coming from the footstep planner (:mod:`.footsteps`), and bends the swing trajectory to it;
4. solves the legs' IK for the pelvis (placed so the CoM lands on the reference) and both soles (:mod:`.leg_ik`);
5. returns joint set points for the end of the tick, their rate (the joint level ramps between ticks) and
   gravity-compensating feedforward torques (Pinocchio, with the weight shared as the ZMP dictates).

It sees only the proprioception (pelvis IMU, foot force/torque, joint-state belief) and its target.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from aihgm.body.valkyrie_table import JOINTS, NOMINAL_POSE
from aihgm.components.impedance import default_gains
from aihgm.components.locomotion import com_plan as cp
from aihgm.components.locomotion.estimator import BaseEstimator
from aihgm.components.locomotion.footsteps import Foothold, StepLimits, next_footstep, other, rot, wrap
from aihgm.components.locomotion.leg_ik import SIDES, LegIK, RobotKinematics, rpy_matrix, yaw_matrix
from aihgm.components.locomotion.swing import SwingFoot


@dataclass(frozen=True)
class WalkParams:
    period: float = 0.04  # s, the stability level's tick
    step_time: float = 0.55  # s, single support
    ds_time: float = 0.10  # s, double support between steps
    swing_height: float = 0.08  # m
    touchdown_depth: float = 0.01  # m below the expected ground at the end of the swing
    sync: float = 0.25  # per tick, pull of the reference LIPM's position toward the estimate
    sync_velocity: float = 0.25  # ... and of its velocity
    sync_deadband: float = 0.03  # m of DCM error tolerated without pulling the reference
    capture_measured: float = 0.5  # weight of the estimated (vs reference) DCM in the step adjustment
    ds_gain: float = 2.0  # DCM gain in double support
    freeze_swing: float = 0.85  # fraction of the swing after which the target no longer moves
    start_time_max: float = 1.2
    reset_on_phase: bool = True  # re-initialise the reference LIPM from the estimate at lift-off and touch-down
    limits: StepLimits = field(default_factory=StepLimits)
    reach_forward: tuple = (-0.30, 0.55)  # step adjustment bounds in the stance foot's frame (m)
    reach_lateral: tuple = (0.18, 0.50)
    pelvis_drop: float = 0.0  # m, lower the pelvis below the nominal stance for more knee travel
    tilt_gain: float = 0.0  # IMU feedback on the pelvis attitude (fraction of the error per tick, integrated)
    gravity_ff: bool = True
    ankle_gain: float = 0.0  # ZMP shift per m of DCM error in single support
    zmp_margin: float = 0.02
    height_scale: float = 1.0  # effective pendulum length / CoM height (the multi-body sways slower than the LIPM)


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


class WalkingController:
    """Walks the pelvis to ``set_target(x, y, heading)`` and stands there; arms follow ``set_arms``."""

    def __init__(self, joints: tuple[str, ...], params: WalkParams = WalkParams(), start=(0.0, 0.0, 0.0),
                 arm_setpoints: dict | None = None):
        self.joints, self.p = tuple(joints), params
        self.kin = RobotKinematics(self.joints)
        self.ik = LegIK(self.kin)
        self.est = BaseEstimator(self.kin)
        self.start = start
        self.q_nominal = np.array([NOMINAL_POSE[n] for n in self.joints])
        self.q_set = self.q_nominal.copy()
        self.arms = {}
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
        self.log: list[dict] = []
        self.state = None
        self.steps_taken = 0
        self.tilt_correction = np.zeros(2)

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
            self.feet[s] = (pos.copy(), float(np.arctan2(R[1, 0], R[0, 0])))
        self.ground = np.mean([self.feet[s][0][2] for s in SIDES])
        self.pelvis_height = st.pelvis[2] - self.ground - self.p.pelvis_drop
        self.com_height = st.com[2] - self.ground - self.p.pelvis_drop
        self.w = cp.omega(self.com_height * self.p.height_scale)
        self.c = st.com[:2].copy()
        self.v = np.zeros(2)
        self.com_offset = (st.com - st.pelvis)[:2]
        self.mode, self.t_phase = "stand", 0.0
        self.stance: str | None = None
        self.swing: SwingFoot | None = None
        self.nominal: Foothold | None = None
        self.final = False
        self.xi_goal = self._midpoint()
        self.zmp = self.c.copy()
        self.z_ref = self.ground + self.pelvis_height
        self.ik.seed(prop.q)
        self.q_set = np.array(prop.q, float)
        for name, angle in self.arms.items():
            self.q_set[self.joints.index(name)] = angle
        self.initialised = True

    def _midpoint(self) -> np.ndarray:
        return (self.feet["left"][0][:2] + self.feet["right"][0][:2]) / 2

    def _foothold(self, side: str) -> Foothold:
        pos, yaw = self.feet[side]
        return Foothold(side, float(pos[0]), float(pos[1]), yaw)

    def _support_polygon(self, sides, margin: float = 0.0) -> np.ndarray:
        pts = []
        for s in sides:
            pos, yaw = self.feet[s]
            R = rot(yaw)
            for dx in (-0.09 + margin, 0.13 - margin):  # sole centre to heel / toe, a little inside the box
                for dy in (-0.06 + margin, 0.06 - margin):
                    pts.append(pos[:2] + R @ np.array([dx, dy]))
        return cp.convex_hull(np.array(pts))

    @property
    def arrived(self) -> bool:
        return self.initialised and self.mode == "stand" and not self._wants_to_walk()

    def _wants_to_walk(self) -> bool:
        if self.target is None:
            return False
        mid = self._midpoint()
        yaw = self._mean_yaw()
        lim = self.p.limits
        far = np.hypot(*(self.target - mid)) > max(2 * lim.arrive_distance, 0.1)
        turn = self.heading is not None and abs(wrap(self.heading - yaw)) > 2 * lim.arrive_heading
        return far or turn

    def _mean_yaw(self) -> float:
        a, b = self.feet["left"][1], self.feet["right"][1]
        return float(a + wrap(b - a) / 2)

    # -- the 25 Hz tick ------------------------------------------------------------------------------------------
    def update(self, prop) -> JointCommand:
        if not self.initialised:
            self._init(prop)
        p, dt, w = self.p, self.p.period, self.w
        expected = None
        if self.mode == "ss":
            expected = {self.stance: True, other(self.stance): self.t_phase > 0.5 * p.step_time}
        st = self.est.update(prop, expected)
        self.state = st
        # reference LIPM pulled toward the estimate
        xi_m = cp.dcm(st.com[:2], st.com_velocity[:2], w)
        err = xi_m - cp.dcm(self.c, self.v, w)
        excess = max(np.hypot(*err) - p.sync_deadband, 0.0)
        if excess > 0:  # pulled only by a DCM error beyond the dead band (a push), not by tracking bias
            gain = excess / np.hypot(*err)
            self.c += p.sync * gain * (st.com[:2] - self.c)
            self.v += p.sync_velocity * gain * (st.com_velocity[:2] - self.v)
        xi_r = cp.dcm(self.c, self.v, w)
        xi = xi_r + p.capture_measured * (xi_m - xi_r)
        self.t_phase += dt
        self._phase_logic(st, xi)
        # ZMP of the reference
        if self.mode == "ss":
            # ankle strategy: the ZMP leaves the foot centre to pull the estimated DCM back to the reference
            zmp = self.feet[self.stance][0][:2] + p.ankle_gain * (xi_m - xi_r)
            zmp = cp.clip_to_polygon(zmp, self._support_polygon([self.stance], margin=p.zmp_margin))
            self._advance_swing(xi, dt)
        else:
            sides = SIDES
            zmp = cp.clip_to_polygon(xi_r + p.ds_gain * (xi_r - self.xi_goal), self._support_polygon(sides))
        self.zmp = zmp
        self.c, self.v = cp.lipm_step(self.c, self.v, zmp, w, dt)
        return self._command(prop, st)

    def _phase_logic(self, st, xi) -> None:
        p = self.p
        if self.mode == "stand":
            self.xi_goal = self._midpoint()
            if self._wants_to_walk() and self.t_phase > 0.2:
                self._begin_walking()
        elif self.mode == "start":
            done = np.linalg.norm(cp.dcm(self.c, self.v, self.w) - self.xi_goal) < 0.02 and self.t_phase > 0.3
            if done or self.t_phase >= p.start_time_max:
                self._begin_swing()
        elif self.mode == "ds":
            if self.t_phase >= p.ds_time - 1e-9:
                if self.final:
                    self.mode, self.t_phase, self.final = "stand", 0.0, False
                    self.xi_goal = self._midpoint()
                else:
                    self._begin_swing()
        elif self.mode == "ss":
            swing = other(self.stance)
            touched = self.t_phase > 0.6 * p.step_time and st.contact[swing]
            if touched or self.t_phase >= p.step_time + 0.1 - 1e-9:
                self._touchdown(swing, st)

    def _plan_next(self, stance: str) -> None:
        """Nominal next foothold for the foot opposite ``stance`` and the DCM offset b that goes with it."""
        p, w = self.p, self.w
        nominal, final = next_footstep(self._foothold(stance), self.target, self.heading, p.limits)
        self.nominal, self.final = nominal, final
        u = self.feet[stance][0][:2]
        if final:
            self.offset = (u - nominal.xy) / 2  # the DCM comes to rest midway between the feet
        else:
            rel = rot(nominal.yaw).T @ (nominal.xy - u)
            sgn = 1.0 if nominal.side == "left" else -1.0
            e = np.exp(w * p.step_time)
            b = np.array([rel[0] / (e - 1.0), -sgn * abs(rel[1]) / (e + 1.0)])
            self.offset = rot(nominal.yaw) @ b

    def _begin_walking(self) -> None:
        mid, yaw = self._midpoint(), self._mean_yaw()
        local = rot(yaw).T @ (self.target - mid)
        heading = np.arctan2(local[1], local[0]) if np.hypot(*local) > self.p.limits.face_distance else \
            (0.0 if self.heading is None else wrap(self.heading - yaw))
        first_swing = "left" if (heading > 0.1 or (abs(heading) <= 0.1 and local[1] > 0.05)) else "right"
        self.stance = other(first_swing)
        self._plan_next(self.stance)
        u = self.feet[self.stance][0][:2]
        self.xi_goal = cp.dcm_start_of_step(u, self.nominal.xy, self.offset, self.w, self.p.step_time)
        self.mode, self.t_phase = "start", 0.0

    def _reset_reference(self) -> None:
        if self.p.reset_on_phase and self.state is not None:
            self.c, self.v = self.state.com[:2].copy(), self.state.com_velocity[:2].copy()

    def _begin_swing(self) -> None:
        p = self.p
        self._reset_reference()
        swing = other(self.stance)
        pos, yaw = self.feet[swing]
        self.swing = SwingFoot((pos[0], pos[1], yaw), pos[2], self.feet[self.stance][0][2] - p.touchdown_depth,
                               p.step_time, p.swing_height)
        self.swing_target = np.array([self.nominal.x, self.nominal.y, self.nominal.yaw])
        self.mode, self.t_phase = "ss", 0.0

    def _advance_swing(self, xi, dt) -> None:
        p = self.p
        swing = other(self.stance)
        if self.swing.t < p.freeze_swing * p.step_time:
            u = self.feet[self.stance][0][:2]
            time_left = max(p.step_time - self.t_phase, 0.0)
            want = cp.capture_footstep(xi, u, self.w, time_left, self.offset)
            # keep the foot reachable and the feet uncrossed (stance foot's frame)
            R = rot(self.feet[self.stance][1])
            rel = R.T @ (want - u)
            sgn = 1.0 if swing == "left" else -1.0
            rel[0] = np.clip(rel[0], *p.reach_forward)
            rel[1] = sgn * np.clip(sgn * rel[1], *p.reach_lateral)
            want = u + R @ rel
            self.swing_target[:2] = want
        yaw_target = self.swing.p[2] + wrap(self.nominal.yaw - self.swing.p[2])
        self.swing_target[2] = yaw_target
        self.swing.advance(self.swing_target, dt)

    def _touchdown(self, swing: str, st) -> None:
        # where the foot really is (kinematics), at the swing's commanded yaw
        pos = st.soles[swing][0].copy() if st.contact[swing] else np.array([*self.swing.p[:2], self.swing.pose()[2]])
        self.feet[swing] = (pos, float(self.swing.p[2]))
        self.stance = swing
        self.swing = None
        self.steps_taken += 1
        self._reset_reference()
        self.mode, self.t_phase = "ds", 0.0
        if self.final:
            self.xi_goal = self._midpoint()
        else:
            self._plan_next(swing)
            u = self.feet[swing][0][:2]
            self.xi_goal = cp.dcm_start_of_step(u, self.nominal.xy, self.offset, self.w, self.p.step_time)

    # -- set points ------------------------------------------------------------------------------------------
    def _command(self, prop, st) -> JointCommand:
        p = self.p
        soles = {}
        for s in SIDES:
            if self.mode == "ss" and s != self.stance:
                x, y, z, yaw = self.swing.pose()
                soles[s] = (np.array([x, y, z]), yaw_matrix(yaw))
            else:
                pos, yaw = self.feet[s]
                soles[s] = (pos, yaw_matrix(yaw))
        if self.mode == "ss":
            ground = self.feet[self.stance][0][2]
            yaw = self.feet[self.stance][1] + wrap(self.swing.p[2] - self.feet[self.stance][1]) / 2
        else:
            ground = np.mean([self.feet[s][0][2] for s in SIDES])
            yaw = self._mean_yaw()
        self.z_ref += 0.3 * (ground + self.pelvis_height - self.z_ref)
        # attitude feedback (integrating the IMU tilt into the commanded attitude) is off by default: tilt_gain 0
        R = st.R
        roll = np.arctan2(R[2, 1], R[2, 2])
        pitch = -np.arcsin(np.clip(R[2, 0], -1, 1))
        self.tilt_correction = np.clip(self.tilt_correction - p.tilt_gain * np.array([roll, pitch]), -0.1, 0.1)
        R_pelvis = rpy_matrix(self.tilt_correction[0], self.tilt_correction[1], yaw)
        pelvis = np.array([self.c[0] - self.com_offset[0], self.c[1] - self.com_offset[1], self.z_ref])
        q_prev = self.q_set
        base = self.q_set.copy()
        q = self.ik.solve(pelvis, R_pelvis, soles, base)
        com = self.ik.com()
        self.com_offset = com[:2] - pelvis[:2]
        for name, angle in self.arms.items():
            q[self.joints.index(name)] = angle
        torso = [i for i, n in enumerate(self.joints) if n.startswith("torso")]
        q[torso] = 0.0
        self.q_set = q
        dq = (q - q_prev) / p.period
        tau = self._gravity(prop, st) if p.gravity_ff else np.zeros(len(self.joints))
        self.time += p.period
        return JointCommand(q=q, dq=dq, tau=tau, kp=self.kp, kd=self.kd, period=p.period)

    def _gravity(self, prop, st) -> np.ndarray:
        """Feedforward torques τ = g(q) − Σ J_sᵀ f_s for the contact wrenches the reference LIPM implies.

        The ground force is m(ω²(c − z), g) with its centre of pressure at the reference ZMP z (not under the CoM:
        a static gravity compensation would ask the stance ankle for the torque that puts the CoP under the CoM,
        which tips the foot whenever the CoM is outside it). In double support the force is shared by where z lies
        between the feet; a foot in the air carries nothing (its own gravity is compensated).
        """
        kin, m, d = self.kin, self.kin.model, self.kin.data
        q = kin.configuration(st.pelvis, st.R, prop.q, out=pin.neutral(m))
        g = pin.computeGeneralizedGravity(m, d, q)
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        z = self.zmp
        if self.mode == "ss":
            share = {self.stance: 1.0, other(self.stance): 0.0}
            foot_cop = {self.stance: z}
        else:
            a, b = self.feet["left"][0][:2], self.feet["right"][0][:2]
            e = b - a
            s = float(np.clip(np.dot(z - a, e) / max(np.dot(e, e), 1e-9), 0.0, 1.0))
            share = {"left": 1.0 - s, "right": s}
            off = z - (a + s * e)
            foot_cop = {"left": a + off, "right": b + off}
        acc = self.w**2 * (self.c - z)
        force = kin.mass * np.array([acc[0], acc[1], 9.81])
        total = g.copy()
        for side, k in share.items():
            if k <= 0:
                continue
            origin = d.oMf[kin.sole[side]].translation
            r = np.array([foot_cop[side][0] - origin[0], foot_cop[side][1] - origin[1], 0.0])
            f = k * force
            wrench = np.concatenate([f, np.cross(r, f)])
            J = pin.getFrameJacobian(m, d, kin.sole[side], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            total -= J.T @ wrench
        return total[kin.v_index]
