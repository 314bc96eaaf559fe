"""The whole-body commander (:class:`WholeBodyCommander`): the plan's references → the joint level's command.

Each tick it solves the whole-body IK (:mod:`.wbik`): the *real* multi-body CoM on the reference (shifted by a
clipped DCM feedback), both soles on their footholds or swing trajectory (a loaded sole turned onto the ground it
stands on, :meth:`~WholeBodyCommander.sole_admittance`), the pelvis upright at its height with the gait's yaw; the swing
leg from the estimated pelvis pose; and returns joint set points for the end of the tick, their rate and feedforward
torques g(q) − Σ Jᵀf for the planned contact wrenches plus the swing leg's inertia (:class:`JointCommand`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from aihgm.body.valkyrie_table import JOINTS, NOMINAL_POSE
from aihgm.components.impedance import default_gains
from aihgm.components.locomotion import gait
from aihgm.components.locomotion.catch import estimated_dcm
from aihgm.components.locomotion.footsteps import other, rot, wrap
from aihgm.components.locomotion.leg_ik import SIDES, LegIK, rpy_matrix, yaw_matrix
from aihgm.components.locomotion.params import WalkParams
from aihgm.components.locomotion.planner import tilt_matrix
from aihgm.components.locomotion.preview import GRAVITY
from aihgm.components.locomotion.small_linalg import cross3, solve
from aihgm.components.locomotion.sole import admit_sole_tilt, sole_cop
from aihgm.components.locomotion.wbik import WholeBodyIK

_LOCAL_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED  # (the enum looked up once)


_SWING_DAMPING = 1e-4 * np.eye(6)  # λ²I of the swing leg's acceleration solve
LEG_JOINTS = ("HipYaw", "HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll")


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


class WholeBodyCommander:
    """Joint set points, gains and feedforward for the planner ``plan``'s references (:meth:`command`).

    ``joints``: the simulator's joint order; ``kin``: the robot model; ``est``: the base-state estimator (the
    angular momentum of the feedback's DCM); ``catch``: the catch policy (no momentum correction during a catch).
    Read-outs: ``dcm_error`` (the feedback's DCM error of the last tick, m), ``q_set`` (the last set points)."""

    def __init__(self, joints: tuple[str, ...], kin, plan, est, catch, params: WalkParams):
        self.joints, self.kin, self.plan, self.est, self.catch, self.p = tuple(joints), kin, plan, est, catch, params
        self.sides = SIDES  # every leg is placed by the IK (a stump by its end point)
        self.stump, self.foot_sides = plan.stump, plan.foot_sides
        self.ik = WholeBodyIK(kin, iterations=params.commander.ik_iterations)
        self.leg_ik = LegIK(kin)
        self.leg_ik_q: dict = {}
        self.q_nominal = np.array([NOMINAL_POSE[n] for n in self.joints])
        self.q_set = self.q_nominal.copy()
        self.leg_names = {s + j for s in SIDES for j in LEG_JOINTS}
        self.fixed_idx = np.array([i for i, n in enumerate(self.joints) if n not in self.leg_names])
        self.arms: dict[str, float] = {}
        self.started = False
        gains = default_gains(self.joints)
        self.kp, self.kd = gains.kp.copy(), gains.kd.copy()
        # a swinging leg's damping raised toward ζ ≈ 0.5 (hip ≈ 4.8 kg·m², knee ≈ 0.7 kg·m²): the default K_d
        # (ζ ≈ 0.14 at the hip) lets a fast swing overshoot its foothold by 10 cm
        self.kd_swing = {}
        for s in SIDES:
            kd = self.kd.copy()
            for suffix, value in params.commander.leg_damping:
                if s + suffix in self.joints:
                    kd[self.joints.index(s + suffix)] = value
            self.kd_swing[s] = kd
        effort = {j.name: j.effort for j in JOINTS}
        self.effort = np.array([effort[n] for n in self.joints])
        self.dcm_error = np.zeros(2)
        # (index constants: each leg's block of the mass matrix; its joints present in the simulator and where they are)
        self._leg_block = {s: np.ix_(kin.leg_v[s], kin.leg_v[s]) for s in SIDES}
        self._leg_present = {s: (kin.leg_in_sim[s] >= 0, kin.leg_in_sim[s][kin.leg_in_sim[s] >= 0]) for s in SIDES}

    def set_arms(self, setpoints: dict) -> None:
        """Arm joint set points from the arm components, held by the whole-body IK from the next tick on."""
        for name, angle in setpoints.items():
            if name not in self.joints or name in self.leg_names:
                raise KeyError(f"set_arms: {name!r} is not an arm or torso joint of this robot")
            self.arms[name] = float(angle)
            if self.started:
                self.q_fixed[self.joints.index(name)] = float(angle)

    def start(self, prop, st) -> None:
        """At the first tick (after the planner's start): seed the IK on the belief, hold the torso upright and the
        arms at their set points, and keep the pelvis height it stands at."""
        self.pelvis_height = st.pelvis[2] - self.plan.ground - self.p.commander.pelvis_drop
        self.ik.seed(st.pelvis, st.R, np.asarray(prop.q, float))
        self.q_set = np.array(prop.q, float)
        self.q_fixed = self.q_set.copy()
        self.q_fixed[self.joints.index("torsoYaw")] = 0.0
        for n in ("torsoPitch", "torsoRoll"):
            self.q_fixed[self.joints.index(n)] = 0.0
        for name, angle in self.arms.items():
            self.q_fixed[self.joints.index(name)] = angle
        self.dcm_error = np.zeros(2)
        self.started = True

    # -- the CoM feedback ----------------------------------------------------------------------------------------------
    def feedback_dcm(self, st, w: float) -> np.ndarray:
        """The DCM that the feedback on the commanded CoM compares with the reference: momentum-corrected
        (``dcm_feedback_momentum``) while no catch is under way, else the plain ξ = c + ċ/ω."""
        momentum = self.p.commander.dcm_feedback_momentum and not self.catch.catching
        return estimated_dcm(st, w, self.plan.com_height, self.kin.mass, self.est if momentum else None)

    # -- the command ---------------------------------------------------------------------------------------------------
    def command(self, prop, st) -> JointCommand:
        """The joint level's command for the end of this tick (the planner's clock)."""
        p, plan = self.p, self.plan
        c, t = p.commander, plan.time
        soles = {}
        yaws = []
        swing = plan.steps[0] if (plan.steps and plan.steps[0].t_lift < t < plan.steps[0].t_land) else None
        for s in self.sides:
            if swing is not None and s == swing.side:
                pose = plan.swing_pose(swing, t)
                phase = min(max((t - swing.t_lift) / (swing.t_land - swing.t_lift), 0.0), 1.0)
                n0 = swing.normal_start if swing.normal_start is not None else np.array([0.0, 0.0, 1.0])
                n1 = swing.normal_end if swing.normal_end is not None else np.array([0.0, 0.0, 1.0])
                normal = (1 - phase) * n0 + phase * n1
            else:
                pose = plan.feet[s]
                normal = plan.normal[s]
            R_sole = tilt_matrix(normal) @ yaw_matrix(pose[3])
            if p.sole.admittance and s in self.foot_sides:
                R_sole = R_sole @ rpy_matrix(plan.sole_tilt[s][0], plan.sole_tilt[s][1], 0.0)
            soles[s] = (pose[:3], R_sole)
            yaws.append(pose[3])
        if swing is not None and c.pelvis_yaw_lift is not None and not swing.airborne and len(yaws) == 2 and \
                plan.turning(swing):
            yaws[self.sides.index(swing.side)] = gait.swing_yaw(swing, t, c.pelvis_yaw_lift)
        yaw = float(yaws[0] + wrap(yaws[1] - yaws[0]) / 2) if len(yaws) == 2 else float(yaws[0])
        ground = float((plan.feet["left"][2] + plan.feet["right"][2]) / 2)
        R_pelvis = yaw_matrix(yaw)
        a = p.amputee
        if self.stump and a.roll_gain and st is not None:  # roll against the measured roll
            Rl = yaw_matrix(float(np.arctan2(st.R[1, 0], st.R[0, 0]))).T @ st.R
            R_pelvis = R_pelvis @ rpy_matrix(-a.roll_gain * float(np.arctan2(Rl[2, 1], Rl[2, 2])), 0.0, 0.0)
        com_cmd = plan.c.copy()
        if c.dcm_gain:
            w = np.sqrt(GRAVITY / plan.com_height)
            self.dcm_error = self.feedback_dcm(st, w) - plan.reference_dcm(w)
            gain = a.dcm_gain if (self.stump and plan.mode == "walk" and a.dcm_gain is not None) else c.dcm_gain
            shift = gain * self.dcm_error
            n = np.hypot(*shift)
            com_cmd -= shift * min(1.0, c.dcm_feedback_max / max(n, 1e-9))
        height = self.pelvis_height
        if c.pelvis_drop_time > 0:  # lowered gradually from the initial height
            height += c.pelvis_drop * (1.0 - gait.minimum_jerk(t / c.pelvis_drop_time)[0])
        q = self.ik.solve(com_cmd, ground + height, R_pelvis, soles, self.q_fixed, self.fixed_idx)
        if swing is not None and c.swing_from_estimate and swing.side in self.foot_sides:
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
        tau = self.feedforward(swing) if c.gravity_ff else np.zeros(len(self.joints))
        if swing is not None and c.swing_inertia_ff and swing.side in self.foot_sides:
            tau += c.swing_inertia_ff * self.swing_inertia(swing, t)
        kd = self.kd_swing[swing.side] if swing is not None else self.kd
        return JointCommand(q=q, dq=dq, tau=tau, kp=self.kp, kd=kd, period=p.period)

    def zmp_split(self, swing) -> tuple[dict, dict]:
        """The preview's ZMP split between the loaded feet: each foot's share of the weight and its centre of pressure
        (world x, y). In double support the share is where the ZMP lies between the feet; a swinging foot has none."""
        plan = self.plan
        z = plan.pc.zmp
        if swing is not None:
            stance = other(swing.side)
            return {stance: 1.0}, {stance: z}
        a, b = plan.feet["left"][:2], plan.feet["right"][:2]
        e = b - a
        s = float(min(max(np.dot(z - a, e) / max(np.dot(e, e), 1e-9), 0.0), 1.0))
        off = z - (a + s * e)
        return {"left": 1.0 - s, "right": s}, {"left": a + off, "right": b + off}

    def sole_admittance(self, prop, st, swing) -> None:
        """Turn each loaded sole onto the ground it stands on (the sole's ``admittance``, :func:`.sole.admit_sole_tilt`);
        unloaded soles return level, and a swinging sole carries the attitude from its planned start to its landing.
        The measured tilt is the sole's attitude (IMU and encoders) against its planned ground. The tilts are the
        planner's ``sole_tilt`` (its ground model)."""
        p, plan = self.p.sole, self.plan
        planned = self.zmp_split(swing)[1]
        for s in self.foot_sides:
            load = st.load.get(s, 0.0)
            if p.plan and swing is not None and swing.side == s and not st.contact.get(s):
                plan.sole_tilt[s][:] = 0.0
                continue
            if not st.contact.get(s) or load < p.load or s not in prop.foot_force:
                plan.sole_tilt[s] *= p.release
                continue
            want = rot(plan.feet[s][3]).T @ (planned.get(s, plan.feet[s][:2]) - plan.feet[s][:2])
            R = plan.ground_frame(s).T @ st.soles[s][1]
            plan.sole_tilt[s] = admit_sole_tilt(
                plan.sole_tilt[s], sole_cop(prop.foot_force[s], prop.foot_torque[s]), want, load,
                pin.rpy.matrixToRpy(R)[:2], self.p.period, damping=p.admittance, band=p.band,
                deadband=p.deadband, follow=p.follow, follow_margin=p.follow_margin, max_tilt=p.max_tilt)

    def swing_inertia(self, swing: gait.Step, t: float) -> np.ndarray:
        """Torques M_ll q̈ on the swing leg's joints for the planned sole acceleration (pelvis taken as unaccelerated):
        q̈ = J_leg⁻¹ (a, α) with the sole acceleration from the swing trajectory by central differences."""
        kin, m, d = self.kin, self.kin.model, self.kin.data
        acc, _ = self.plan.sole_acceleration(swing, t)
        q = self.leg_ik.q if self.p.commander.swing_from_estimate else self.ik.q
        pin.computeJointJacobians(m, d, q)
        J = pin.getFrameJacobian(m, d, kin.sole[swing.side], _LOCAL_WORLD_ALIGNED)[:, kin.leg_v[swing.side]]
        qdd = solve(J.T @ J + _SWING_DAMPING, J.T @ np.array([acc[0], acc[1], acc[2], 0.0, 0.0, acc[3]]))
        M = pin.crba(m, d, q)
        tau_leg = M[self._leg_block[swing.side]] @ qdd  # (np.ix_'s copy keeps M's memory order, hence its product)
        out = np.zeros(len(self.joints))
        present, idx = self._leg_present[swing.side]
        out[idx] = tau_leg[present]
        return out

    def feedforward(self, swing) -> np.ndarray:
        """τ = g(q) − Σ J_sᵀ f_s for the planned contact wrenches, at the commanded configuration.

        The ground force is m(c̈, g) of the preview's CoM with its centre of pressure at the preview's ZMP; in double
        support it is shared by where that ZMP lies between the feet; a swinging foot carries nothing.
        """
        kin, m, d = self.kin, self.kin.model, self.kin.data
        q = self.ik.q
        g = pin.computeGeneralizedGravity(m, d, q)
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        acc = self.plan.pc.x[2]
        share, cop = self.zmp_split(swing)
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
            J = pin.getFrameJacobian(m, d, kin.sole[side], _LOCAL_WORLD_ALIGNED)
            total -= J.T @ wrench
        return total[kin.v_index]
