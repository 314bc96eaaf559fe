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

No simulator ground truth enters; drift comes from foot slip and encoder noise only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from aihgm.components.locomotion.leg_ik import SIDES, STUMP_RADIUS, RobotKinematics, plane_height, quat_wxyz_to_matrix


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
                 release_load: float = 60.0, stump_height: float = 0.02, ground_snap: float = 0.03):
        self.kin = kin
        self.stump_height = stump_height  # m, above the anchored foot's ground at which a stump may touch down
        self._shank = {s: None for s in kin.stump}  # the stump's shank attitude at the last update (rolling)
        self._up = np.array([0.0, 0.0, STUMP_RADIUS])
        self.contact_load, self.release_load = contact_load, release_load
        self.pelvis = np.array(start_pelvis, float)
        self.anchors: dict = {s: None for s in SIDES}
        self.contact = {s: False for s in SIDES}
        self._q = pin.neutral(kin.model)
        self._v = np.zeros(kin.model.nv)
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
        return self.update(prop)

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
        q[kin.q_index] = prop.q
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
                self.anchors[s] = self.anchors[s] + np.cross(pin.log3(R_shank @ self._shank[s].T), self._up)
            self._shank[s] = R_shank
        # anchor newly loaded feet using the estimate from the feet already anchored
        anchored = [s for s in loaded if self.anchors[s] is not None]
        if anchored:
            w = np.array([max(load[s], 1.0) for s in anchored])
            pelvis = sum(wi * (self.anchors[s] - rel[s][0]) for wi, s in zip(w, anchored)) / w.sum()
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
        v[kin.v_index] = prop.dq
        A, b = [], []
        top = max(load[s] for s in loaded)
        for s in loaded:
            if top > 0 and load[s] < 0.3 * top:  # a foot barely loaded may be sliding or lifting: no velocity evidence
                continue
            wgt = np.sqrt(max(load[s], 1.0) / max(top, 1.0))
            J = kin.contact_jacobian(d, s)
            A.append(wgt * J[:, :3]), b.append(-wgt * (J @ v))
        A, b = np.vstack(A), np.concatenate(b)
        v_local = np.linalg.lstsq(A, b, rcond=None)[0]  # base linear velocity in the pelvis frame
        v[:3] = v_local
        Jc = pin.jacobianCenterOfMass(m, d, self._q, True)
        com_rel = d.com[0].copy()
        com_vel = Jc @ v
        self.state = BaseState(
            pelvis=pelvis.copy(), R=R, velocity=R @ v_local, com=pelvis + com_rel, com_velocity=com_vel,
            contact=dict(self.contact), load=load,
            soles={s: (pelvis + rel[s][0], rel[s][1]) for s in SIDES},
            anchors={s: (None if self.anchors[s] is None else self.anchors[s].copy()) for s in SIDES},
            yaw=float(np.arctan2(R[1, 0], R[0, 0])))
        return self.state
