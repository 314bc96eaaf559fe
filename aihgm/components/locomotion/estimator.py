"""Base state estimation from what the stability level may see: pelvis IMU, foot force/torque, joint-state belief.

* Orientation: the pelvis IMU's orientation (and its gyro for the angular rate).
* Contact: a foot is in contact while its sensed normal load exceeds ``contact_load`` (with hysteresis). A leg
  without a force sensor (an amputee's stump, whose contact point is the shank capsule's end) is given the load
  the sensed feet do not carry, m g − Σ f_z (the robot's weight from the model, vertical acceleration neglected).
* Position (leg odometry): a foot that comes into contact is anchored where kinematics put it at that instant;
  while anchored, pelvis = anchor − R·r_sole(q), with r_sole the sole centre relative to the pelvis from forward
  kinematics. With both feet down the two estimates are averaged, weighted by load.
* A stump's contact point rolls with it: its anchor moves by dθ × (0, 0, r) as the shank turns by dθ. It sinks
  under load, so a foot landing after the stump alone carried the robot takes the height of its last ground plane.
* Velocity: the anchored feet do not move, J_sole [v_pelvis; ω; q̇] = 0, solved (least squares over the loaded
  feet) for the pelvis' linear velocity given ω from the gyro; the CoM velocity is then J_com [v; ω; q̇].

* Velocity fusion (optional, :class:`VelocityFusion`): the IMU's accelerometer, integrated between ticks, predicts the
  pelvis velocity and the kinematic velocity above corrects it (a Kalman filter, after Bloesch et al. 2012); the CoM
  velocity keeps the kinematic relative part J_com [v; ω; q̇] − v and takes the fused pelvis velocity.

No simulator ground truth enters; drift comes from foot slip and encoder noise only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from aihgm.body.valkyrie_table import PELVIS_IMU
from aihgm.components.locomotion.leg_ik import SIDES, STUMP_RADIUS, RobotKinematics, plane_height, quat_wxyz_to_matrix
from aihgm.components.locomotion.small_linalg import as_index, cross3, lstsq


IMU_OFFSET = np.array(PELVIS_IMU)  # the pelvis IMU's site in the pelvis frame


def _rotation_table() -> np.ndarray:
    """(48, 3): C with R(q) a = Σ_jkl q_j q_k a_l C[(j, k, l)] for unit quaternions q = (w, x, y, z), from the
    homogeneous form of the rotation matrix (w² + x² + y² + z² = 1), symmetrised over (j, k)."""
    def rotation(q):
        w, x, y, z = q
        return np.array([[w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
                         [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
                         [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z]])

    e = np.eye(4)
    table = np.zeros((4, 4, 3, 3))  # [j, k, i, l]
    for j in range(4):
        for k in range(4):
            table[j, k] = rotation(e[j]) if j == k else 0.5 * (rotation(e[j] + e[k]) - rotation(e[j]) - rotation(e[k]))
    return table.transpose(0, 1, 3, 2).reshape(48, 3)


_ROTATION = _rotation_table()


class VelocityFusion:
    """Kalman filter on the IMU site's world velocity v, fusing its accelerometer with leg kinematics.

    The accelerometer reads the proper acceleration in the IMU frame, a = Rᵀ (v̇ − g) (+9.81 up at rest), so between
    two ticks v moves by Δv = Σ_i (R_i a_i + g) δt_i over the samples since the last tick. Per axis (the three share
    one variance P):

        predict   v⁻ = v + Δv,                 P⁻ = P + q² Δt          (q: the integrated acceleration's noise)
        correct   z = a loaded foot's kinematic velocity (the foot still), r its standard deviation:
                  K = P⁻ / (P⁻ + r²),   v = v⁻ + K (z − v⁻),   P = (1 − K) P⁻

    The caller raises r for a foot just landed or lightly loaded. An innovation beyond ``gate`` standard deviations,
    |z − v⁻|² > gate² (P⁻ + r²), is a slipping or bouncing foot and is dropped. No measurement (no foot loaded): the
    prediction alone.
    """

    def __init__(self, q: float = 0.05, gate: float = 3.0):
        self.q, self.gate = q, gate
        self.v: np.ndarray | None = None
        self.P = 0.0

    def predict(self, dv, dt: float) -> None:
        if self.v is not None:
            self.v = self.v + np.asarray(dv, float)
            self.P += self.q ** 2 * dt

    def correct(self, z, r: float) -> bool:
        """Take the measurement z (std r); False if it was rejected as an outlier."""
        z = np.asarray(z, float)
        if self.v is None:  # the first measurement starts the filter
            self.v, self.P = z.copy(), r ** 2
            return True
        r2 = r ** 2
        nu = z - self.v
        if float(nu @ nu) > self.gate ** 2 * (self.P + r2):
            return False
        K = self.P / (self.P + r2)
        self.v = self.v + K * nu
        self.P *= 1.0 - K
        return True


@dataclass
class BaseState:
    pelvis: np.ndarray  # world position of the pelvis origin
    R: np.ndarray  # pelvis orientation (world from pelvis)
    velocity: np.ndarray  # pelvis linear velocity (world)
    com: np.ndarray
    com_velocity: np.ndarray
    contact: dict  # side -> bool
    load: dict  # side -> normal load (N)
    soles: dict  # side -> (position, rotation) in the world, from kinematics
    anchors: dict  # side -> anchored sole position (world) or None
    yaw: float


class BaseEstimator:
    def __init__(self, kin: RobotKinematics, start_pelvis=(0.0, 0.0, 1.0), contact_load: float = 120.0,
                 release_load: float = 60.0, stump_height: float = 0.02, ground_snap: float = 0.03,
                 fusion: VelocityFusion | None = None, r_kin: float = 0.1, r_touchdown: float = 0.3,
                 touchdown_ticks: int = 2, period: float = 0.04):
        """``fusion``: fuse the IMU's accelerometer into the velocity (None: kinematic velocity only). Each loaded
        foot's own kinematic velocity is then a measurement with standard deviation ``r_kin`` scaled by √(top load /
        its load), or ``r_touchdown`` for ``touchdown_ticks`` after its contact onset; while no loaded foot is
        anchored (both feet bouncing off the ground after a long step) the pelvis moves with the last fused
        velocity (without it, it stays where it was, and the next foot to land is anchored that far off).
        ``period``: the update's interval (the accelerometer's sample at an update covers what :meth:`imu_sample`
        did not)."""
        self.kin = kin
        self.fusion, self.touchdown_ticks, self.period = fusion, touchdown_ticks, period
        self.r_kin, self.r_touchdown = r_kin, r_touchdown
        self.kinematic_velocity = np.zeros(3)  # the pelvis' world velocity from the legs alone (last update)
        self.foot_velocities: dict = {}  # side -> the pelvis' world velocity that foot's kinematics implies
        self._dv, self._dt = np.zeros(3), 0.0  # the accelerometer's integral since the last update
        self.mean_acceleration = np.zeros(3)  # the pelvis IMU's mean world acceleration over the last interval (fused)
        self.contact_age = {s: 0 for s in SIDES}  # updates since each leg's contact onset (0: not in contact)
        self.stump_height = stump_height  # m, above the anchored foot's ground at which a stump may touch down
        self._shank = {s: None for s in kin.stump}  # the stump's shank attitude at the last update (rolling)
        self._up = np.array([0.0, 0.0, STUMP_RADIUS])
        self.contact_load, self.release_load = contact_load, release_load
        self.pelvis = np.array(start_pelvis, float)
        self.anchors: dict = {s: None for s in SIDES}
        self.contact = {s: False for s in SIDES}
        self._q = pin.neutral(kin.model)
        self._v = np.zeros(kin.model.nv)
        self._q_index, self._v_index = as_index(kin.q_index), as_index(kin.v_index)  # (slices where consecutive)
        self._momentum_data = kin.model.createData()  # (its own, for ``angular_momentum``)
        self.state: BaseState | None = None
        self._ground = None  # (point, normal) of the ground a sensed foot last stood on
        self.ground_snap = ground_snap

    def initialise(self, prop, pelvis_xy=(0.0, 0.0)) -> BaseState:
        """Start on both feet: the pelvis at ``pelvis_xy`` and a height such that the lowest sole is at z = 0."""
        R = quat_wxyz_to_matrix(prop.pelvis_orientation)
        rel = self._relative_soles(prop, R)
        sensed = [s for s in SIDES if s in prop.foot_force] or list(SIDES)
        low = min(rel[s][0][2] for s in sensed)
        self.pelvis = np.array([pelvis_xy[0], pelvis_xy[1], -low])
        for s in SIDES:  # a leg without a sensor is down only if kinematics puts it on the ground
            down = s in sensed or rel[s][0][2] - low < 0.01
            self.anchors[s] = self.pelvis + rel[s][0] if down else None
            self.contact[s] = down
        self._dv[:], self._dt = 0.0, 0.0
        if self.fusion is not None:
            self.fusion.v = None
        return self.update(prop)

    def imu_sample(self, accelerometer, orientation, dt: float) -> None:
        """One accelerometer sample between updates (proper acceleration a in the IMU frame, the IMU's orientation
        quaternion w, x, y, z), covering ``dt``: Δv += (R a + g) dt for the velocity fusion.

        Called at the joint loop's 500 Hz, so R a is the quaternion rotation a + w t + u × t, t = 2 u × a (u the
        quaternion's vector part), in plain floats (no 3×3 matrix)."""
        w, x, y, z = np.asarray(orientation, float).tolist()
        ax, ay, az = np.asarray(accelerometer, float).tolist()
        tx, ty, tz = 2.0 * (y * az - z * ay), 2.0 * (z * ax - x * az), 2.0 * (x * ay - y * ax)
        dv = self._dv
        dv[0] += (ax + w * tx + y * tz - z * ty) * dt
        dv[1] += (ay + w * ty + z * tx - x * tz) * dt
        dv[2] += (az + w * tz + x * ty - y * tx - 9.81) * dt
        self._dt += dt

    def imu_samples(self, accelerometers: np.ndarray, orientations: np.ndarray, dt: float) -> None:
        """:meth:`imu_sample` for k samples at once ((k, 3) and (k, 4), each covering ``dt``): Δv += Σ (R_i a_i + g) dt
        (equal to the samples one by one, to rounding). For a unit quaternion R(q) a = Σ_jkl q_j q_k a_l C_jkl is a
        homogeneous quadratic form in q, so the sum over samples is one matrix product (:data:`_ROTATION`)."""
        k = len(accelerometers)
        if not k:
            return
        products = (orientations[:, :, None] * orientations[:, None, :]).reshape(k, 16, 1) * accelerometers[:, None, :]
        self._dv += dt * (products.reshape(k, 48).sum(axis=0) @ _ROTATION)
        self._dv[2] -= 9.81 * dt * k
        self._dt += dt * k

    @property
    def integrated(self) -> tuple[np.ndarray, float]:
        """(Δv, Δt): the accelerometer's integral Σ (R a + g) δt since the last update, and the time it covers."""
        return self._dv.copy(), self._dt

    def _snap_to_ground(self, side: str) -> None:
        """A sensed foot landing while only a stump carried the estimate takes its height from the ground its foot
        last stood on (the plane through that sole), where kinematics put it within ``ground_snap`` of it: the
        stump's point contact sinks under load, and chaining its height foot to stump to foot ratchets the estimate up
        by that sink every cycle (≈ 1 cm per cycle: 15 cm in 24 s of walking, measured)."""
        if self._ground is None:
            return
        x, y, z = self.anchors[side]
        plane = plane_height(*self._ground, x, y)
        if abs(z - plane) < self.ground_snap:
            self.anchors[side][2] = plane

    def angular_momentum(self) -> np.ndarray:
        """The centroidal angular momentum L (world frame, kg·m²/s) of the last update's configuration and velocity."""
        return pin.computeCentroidalMomentum(self.kin.model, self._momentum_data, self._q, self._v).angular.copy()

    def _relative_soles(self, prop, R):
        kin, q = self.kin, self._q
        q[:3] = 0.0
        q[3:7] = pin.Quaternion(R).coeffs()
        q[self._q_index] = prop.q
        pin.computeJointJacobians(kin.model, kin.data, q)
        pin.updateFramePlacements(kin.model, kin.data)
        return {s: (kin.contact_point(kin.data, s), kin.data.oMf[kin.contact[s]].rotation.copy()) for s in SIDES}

    def loads(self, prop) -> dict:
        """Normal load per leg: a foot's F/T, or for a leg without one the weight the sensed feet do not carry."""
        load = {s: -float(prop.foot_force[s][2]) for s in SIDES if s in prop.foot_force}
        rest = max(self.kin.mass * 9.81 - sum(load.values()), 0.0)
        for s in SIDES:
            load.setdefault(s, rest)
        return load

    def update(self, prop, expected_contact: dict | None = None) -> BaseState:
        """``expected_contact`` (side -> bool) lets the walker veto a contact (a swing foot brushing the ground)."""
        kin, m, d = self.kin, self.kin.model, self.kin.data
        R = quat_wxyz_to_matrix(prop.pelvis_orientation)
        rel = self._relative_soles(prop, R)  # also leaves the Jacobians of this configuration in d
        load = self.loads(prop)
        # a leg without a sensor newly touches down only where kinematics from an anchored foot put it near the
        # ground (its load is inferred, so a foot's F/T dropout must not make it a contact; with no foot anchored it waits)
        ref = [s for s in SIDES if s in prop.foot_force and self.anchors[s] is not None]
        for s in SIDES:
            allowed = True if expected_contact is None else expected_contact.get(s, True)
            if s not in prop.foot_force and not self.contact[s]:
                height = min(((self.pelvis + rel[s][0])[2] - self.anchors[f][2] for f in ref), default=np.inf)
                allowed = allowed and height < self.stump_height
            if self.contact[s]:
                self.contact[s] = load[s] > self.release_load
            else:
                self.contact[s] = allowed and load[s] > self.contact_load
        loaded = [s for s in SIDES if self.contact[s]]
        if not loaded:  # flight or a fall: keep the last pelvis estimate, pick the more loaded foot
            loaded = [max(SIDES, key=lambda s: load[s])]
        # a stump rolls: its contact point (below the sphere's centre) moves by dθ × r_up as the shank turns by dθ
        for s in kin.stump:
            R_shank = rel[s][1]
            if self.anchors[s] is not None and self._shank[s] is not None:
                self.anchors[s] = self.anchors[s] + cross3(pin.log3(R_shank @ self._shank[s].T), self._up)
            self._shank[s] = R_shank
        # anchor newly loaded feet using the estimate from the feet already anchored
        anchored = [s for s in loaded if self.anchors[s] is not None]
        if anchored:
            w = np.array([max(load[s], 1.0) for s in anchored])
            pelvis = sum(wi * (self.anchors[s] - rel[s][0]) for wi, s in zip(w, anchored)) / w.sum()
        elif self.fusion is not None and self.state is not None:
            pelvis = self.pelvis + self.period * self.state.velocity  # no foot anchored: carried by the fused velocity
        else:
            pelvis = self.pelvis
        for s in SIDES:
            if self.contact[s] and self.anchors[s] is None:
                self.anchors[s] = pelvis + rel[s][0]
                if s in prop.foot_force and any(self.anchors[f] is not None for f in kin.stump) and \
                        not any(self.anchors[f] is not None for f in ref if f != s):
                    self._snap_to_ground(s)
            elif not self.contact[s]:
                self.anchors[s] = None
        for s in SIDES:  # the ground a sensed foot stands on: (sole centre, sole normal)
            if s in prop.foot_force and self.anchors[s] is not None:
                self._ground = (self.anchors[s].copy(), rel[s][1][:, 2].copy())
        self.pelvis = pelvis
        # velocities from the stance constraint
        omega = np.asarray(prop.pelvis_gyro, float)
        v = self._v
        v[:] = 0.0
        v[3:6] = omega
        v[self._v_index] = prop.dq
        A, b, feet = [], [], {}
        top = max(load[s] for s in loaded)
        for s in loaded:
            if top > 0 and load[s] < 0.3 * top:  # a foot barely loaded may be sliding or lifting: no velocity evidence
                continue
            wgt = np.sqrt(max(load[s], 1.0) / max(top, 1.0))
            J = kin.contact_jacobian(d, s)
            Jv = J @ v
            A.append(wgt * J[:, :3]), b.append(-wgt * Jv)
            feet[s] = (wgt, J[:, :3], -Jv)
        A, b = (A[0], b[0]) if len(A) == 1 else (np.vstack(A), np.concatenate(b))
        v_local = lstsq(A, b)  # base linear velocity in the pelvis frame
        for s in SIDES:
            self.contact_age[s] = self.contact_age[s] + 1 if self.contact[s] else 0
        self.kinematic_velocity = R @ v_local
        if self.fusion is not None:
            self.foot_velocities = {s: (wgt, R @ lstsq(Js, bs))
                                    for s, (wgt, Js, bs) in feet.items()}
            v_local = R.T @ self._fuse(prop, R, self.kinematic_velocity.copy(), omega)
        v[:3] = v_local
        # (the joint Jacobians of this configuration are in d from _relative_soles: the same numbers as with q)
        Jc = pin.jacobianCenterOfMass(m, d, True)
        com_rel = d.com[0].copy()
        com_vel = Jc @ v
        self.state = BaseState(
            pelvis=pelvis.copy(), R=R, velocity=R @ v_local, com=pelvis + com_rel, com_velocity=com_vel,
            contact=dict(self.contact), load=load,
            soles={s: (pelvis + rel[s][0], rel[s][1]) for s in SIDES},
            anchors={s: (None if self.anchors[s] is None else self.anchors[s].copy()) for s in SIDES},
            yaw=float(np.arctan2(R[1, 0], R[0, 0])))
        return self.state

    def _fuse(self, prop, R, v_kin, omega) -> np.ndarray:
        """The pelvis' world velocity fused with the accelerometer (:class:`VelocityFusion` on the IMU's site, whose
        velocity is the pelvis' plus ω × R r_imu); the accelerometer's sample at this update covers the rest of the
        interval that :meth:`imu_sample` did not."""
        rest = self.period - self._dt
        if rest > 1e-9:
            self.imu_sample(prop.pelvis_accelerometer, prop.pelvis_orientation, rest)
        lever = cross3(R @ omega, R @ IMU_OFFSET)
        f = self.fusion
        self.mean_acceleration = self._dv / self._dt  # (Σ (R a + g) δt / Δt over the interval: a read-out)
        f.predict(self._dv, self._dt)
        self._dv[:], self._dt = 0.0, 0.0
        landing = {s for s in SIDES if 0 < self.contact_age[s] <= self.touchdown_ticks}
        if any(self.contact.values()):  # else no foot on the ground: the accelerometer alone
            for s, (wgt, v_s) in self.foot_velocities.items():
                f.correct(v_s + lever, (self.r_touchdown if s in landing else self.r_kin) / wgt)
        return (f.v if f.v is not None else v_kin + lever) - lever


def make_estimator(kin: RobotKinematics, params) -> BaseEstimator:
    """The base-state estimator a walking policy with :class:`~.params.WalkParams` ``params`` is tuned for."""
    fusion = VelocityFusion(params.estimator.q, params.estimator.gate) if params.estimator.fusion else None
    return BaseEstimator(kin, fusion=fusion, r_kin=params.estimator.r, r_touchdown=params.estimator.r_touchdown,
                         touchdown_ticks=params.estimator.touchdown_ticks, period=params.period)
