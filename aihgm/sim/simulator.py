"""The MuJoCo simulator: the one stateful object, stepping the world at 500 Hz.

The robot acts only through its joint torques (clipped at the effort limits); world mechanisms (door, belts)
act on world bodies; the only other force on the robot is a declared, logged push. The initial pose is set once,
at reset, with the soles resting on the ground. Everything is addressed by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from aihgm.body import JOINT_NAMES, geometry_extent_z
from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.worlds.world import World

NOISE_BLOCK = 100  # physics steps of sensor noise drawn at once


def _as_slice(indices: np.ndarray):
    """``indices`` as a slice when they are consecutive, else as they are."""
    if len(indices) and np.array_equal(indices, np.arange(indices[0], indices[0] + len(indices))):
        return slice(int(indices[0]), int(indices[0]) + len(indices))
    return indices


@dataclass(frozen=True)
class Proprioception:
    """What the robot's own sensors report at one instant (encoder noise included)."""

    time: float
    q: np.ndarray  # joint encoders, rad (Simulator.joints order)
    dq: np.ndarray  # joint velocities, rad/s
    pelvis_orientation: np.ndarray  # IMU quaternion (w, x, y, z)
    pelvis_gyro: np.ndarray
    pelvis_accelerometer: np.ndarray
    torso_orientation: np.ndarray
    torso_gyro: np.ndarray
    foot_force: dict[str, np.ndarray]  # side -> 3-vector in the foot frame (missing side: amputated)
    foot_torque: dict[str, np.ndarray]


class Simulator:
    """Steps a :class:`~aihgm.worlds.world.World`; reads sensors by name; applies joint torques."""

    def __init__(self, world: World, seed: int = 0, encoder_noise: float | None = None, pose: dict[str, float] | None = None):
        """``encoder_noise`` (rad) overrides the world's own ``encoder_noise`` when given."""
        self.world = world
        self.model, self.data = world.compile()
        self.rng = np.random.default_rng(seed)
        self.encoder_noise = float(world.encoder_noise if encoder_noise is None else encoder_noise)
        self.velocity_noise = float(world.velocity_noise)
        names = {self.model.joint(i).name for i in range(self.model.njnt)}
        self.joints: tuple[str, ...] = tuple(n for n in JOINT_NAMES if n in names)
        self._qpos = np.array([self.model.joint(n).qposadr[0] for n in self.joints])
        self._qvel = np.array([self.model.joint(n).dofadr[0] for n in self.joints])
        self._actuator = np.array([self.model.actuator(n).id for n in self.joints])
        # the same addresses as slices where contiguous (the usual case): a 500 Hz read costs less than by index
        self._qpos_at, self._qvel_at, self._ctrl_at = (_as_slice(a) for a in (self._qpos, self._qvel, self._actuator))
        self.effort = self.model.actuator_ctrlrange[self._actuator, 1].copy()
        joint_ids = [self.model.joint(n).id for n in self.joints]
        self.velocity_limit = self.model.jnt_user[joint_ids, 0].copy() if self.model.nuser_jnt else np.full(len(joint_ids), np.inf)
        self._pelvis = self.model.body("pelvis").id
        self._base_qpos = self.model.joint("floating_base").qposadr[0]
        self._sensor = {self.model.sensor(i).name: slice(self.model.sensor_adr[i], self.model.sensor_adr[i] + self.model.sensor_dim[i])
                        for i in range(self.model.nsensor)}
        self.sides = tuple(s for s in ("left", "right") if f"{s}_foot_ft:force" in self._sensor)
        self._imu_accelerometer = self._sensor["pelvis_imu:accelerometer"]
        self._imu_orientation = self._sensor["pelvis_imu:orientation"]
        self._negative_effort = -self.effort
        self._zero_torque = np.zeros(len(self.joints))
        # the encoders' and velocity sensors' noise, drawn NOISE_BLOCK steps at a time (the same stream, in the same
        # order, as one draw per channel per step)
        self._noise_scale = np.array([s for s in (self.encoder_noise, self.velocity_noise) if s > 0])[:, None]
        self._noise_block = np.empty((0, len(self._noise_scale), len(self.joints)))
        self._noise_row = 0
        self.reset(pose)

    # -- set-up -------------------------------------------------------------------------------------------------
    def reset(self, pose: dict[str, float] | None = None) -> None:
        """Put the robot at the world's start in ``pose`` (default: nominal stance), lowest point on the ground."""
        mujoco.mj_resetData(self.model, self.data)
        pose = NOMINAL_POSE if pose is None else pose
        unknown = sorted(set(pose) - set(JOINT_NAMES))
        if unknown:
            raise KeyError(f"unknown joint names in pose: {', '.join(unknown)}")
        for name, angle in pose.items():
            if name in self.joints:
                self.data.joint(name).qpos[0] = angle
        x, y, heading = self.world.start
        base = self.data.qpos[self._base_qpos:self._base_qpos + 7]
        base[:3] = (x, y, 0.0)
        base[3:] = (np.cos(heading / 2), 0.0, 0.0, np.sin(heading / 2))
        mujoco.mj_kinematics(self.model, self.data)
        robot_low, _ = self._robot_extent()
        base[2] = -robot_low + 0.001
        mujoco.mj_forward(self.model, self.data)
        for _ in range(5):  # standing on something above the floor (a plate, a ramp): lift clear of it
            depth = self._robot_penetration()
            if depth <= 0.0:
                break
            base[2] += depth + 0.001
            mujoco.mj_forward(self.model, self.data)

    def _robot_penetration(self) -> float:
        """Deepest overlap (m) between a robot geom and anything else, from the current contacts."""
        root = self.model.body_rootid[self.model.geom_bodyid]
        deepest = 0.0
        for contact in self.data.contact[: self.data.ncon]:
            if (root[contact.geom1] == self._pelvis) != (root[contact.geom2] == self._pelvis):
                deepest = max(deepest, -contact.dist)
        return deepest

    def _robot_extent(self) -> tuple[float, float]:
        return geometry_extent_z(self.model, self.data, root=self._pelvis)

    # -- sensing ------------------------------------------------------------------------------------------------
    def sensor(self, name: str) -> np.ndarray:
        try:
            return self.data.sensordata[self._sensor[name]].copy()
        except KeyError:
            raise KeyError(f"no sensor {name!r}; known: {', '.join(self._sensor)}") from None

    def sense_pelvis_imu(self) -> tuple[np.ndarray, np.ndarray]:
        """The pelvis IMU's accelerometer (proper acceleration, IMU frame) and orientation (w, x, y, z): what the
        500 Hz loop hands the estimator between the walker's ticks (copies, by cached slices)."""
        d = self.data.sensordata
        return d[self._imu_accelerometer].copy(), d[self._imu_orientation].copy()

    def sense_joints(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint encoders and velocity sensors, each with its white noise: what the 500 Hz joint level reads."""
        d = self.data
        if self._noise_row == len(self._noise_block):
            self._noise_block = self.rng.normal(0.0, self._noise_scale, (NOISE_BLOCK, *self._noise_block.shape[1:]))
            self._noise_row = 0
        noise = iter(self._noise_block[self._noise_row])
        self._noise_row += 1
        q = d.qpos[self._qpos_at] + (next(noise) if self.encoder_noise > 0 else 0.0)
        dq = d.qvel[self._qvel_at] + (next(noise) if self.velocity_noise > 0 else 0.0)
        return q, dq

    def sense(self) -> Proprioception:
        """Everything proprioceptive (the encoders drawn as in :meth:`sense_joints`), IMUs and foot force/torque."""
        d = self.data
        q, dq = self.sense_joints()
        return Proprioception(
            time=float(d.time), q=q, dq=dq,
            pelvis_orientation=self.sensor("pelvis_imu:orientation"), pelvis_gyro=self.sensor("pelvis_imu:gyro"),
            pelvis_accelerometer=self.sensor("pelvis_imu:accelerometer"),
            torso_orientation=self.sensor("torso_imu:orientation"), torso_gyro=self.sensor("torso_imu:gyro"),
            foot_force={s: self.sensor(f"{s}_foot_ft:force") for s in self.sides},
            foot_torque={s: self.sensor(f"{s}_foot_ft:torque") for s in self.sides},
        )

    # -- acting -------------------------------------------------------------------------------------------------
    def step(self, torque: np.ndarray) -> None:
        """Apply joint torques (``self.joints`` order) for one 2 ms step.

        The drives clip each torque at the effort limit and, at or beyond the joint's velocity limit, deliver no
        torque that would speed the joint up further (the motor's torque-speed limit).
        """
        torque = np.asarray(torque, dtype=float)
        if torque.shape != (len(self.joints),):
            raise ValueError(f"torque must have shape ({len(self.joints)},) for joints {self.joints}, got {torque.shape}")
        if math.isnan(torque.dot(self._zero_torque)):  # 0·τ is NaN exactly when some τ is NaN or ±inf
            raise ValueError("torque contains NaN or inf")
        torque = np.minimum(np.maximum(torque, self._negative_effort), self.effort)  # (np.clip's wrapper costs more)
        speed = self.data.qvel[self._qvel_at]
        at_limit = np.abs(speed) >= self.velocity_limit
        if np.count_nonzero(at_limit):  # (cheaper than .any() at 500 Hz)
            torque[at_limit & (torque * speed > 0)] = 0.0
        self.data.ctrl[self._ctrl_at] = torque
        for mechanism in self.world.mechanisms:
            mechanism.update(self.model, self.data)
        mujoco.mj_step(self.model, self.data)

    # -- ground truth for logs and summaries (never an input to a controller) -----------------------------------
    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def dt(self) -> float:
        return float(self.model.opt.timestep)

    def pelvis_position(self) -> np.ndarray:
        return self.data.xpos[self._pelvis].copy()

    def pelvis_height(self) -> float:
        return float(self.data.xpos[self._pelvis, 2])

    def pelvis_tilt(self) -> float:
        """Angle (rad) between the pelvis z axis and the vertical (in plain floats: read every step, where NumPy's
        scalar clip and arccos cost 5× more)."""
        return math.acos(min(max(float(self.data.xmat[self._pelvis, 8]), -1.0), 1.0))

    def joint_positions(self) -> np.ndarray:
        return self.data.qpos[self._qpos].copy()

    def mechanism_status(self) -> dict:
        out = {}
        for mechanism in self.world.mechanisms:
            out.update(mechanism.status())
        return out
