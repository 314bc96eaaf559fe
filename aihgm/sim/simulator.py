r"""The MuJoCo simulator: the one stateful object, stepping the world at 500 Hz.

The robot acts only through its joint torques, which reach the joints through the drives' torque loop (a
first-order lag) and are clipped at the effort limits; world mechanisms (door, belts) act on world bodies; the only
other force on the robot is a declared, logged push. The initial pose is set once, at reset, with the soles resting
on the ground. Everything is addressed by name. The robot's sensors (:meth:`Simulator.sense` and the fast paths)
carry the world's declared :class:`~aihgm.sim.sensors.SensorNoise`; :meth:`Simulator.sensor` reads exact values,
for ground truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from aihgm.body import JOINT_NAMES, geometry_extent_z
from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.sim.sensors import NoiseStream, SensorNoise, quaternion_products

if TYPE_CHECKING:  # (a run-time import would be circular: the world declares its SensorNoise from this package)
    from aihgm.worlds.world import World

NOISE_BLOCK = 100  # physics steps of sensor noise drawn at once
ACTUATOR_TIME_CONSTANT = 0.004  # s: a torque bandwidth of ≈ 40 Hz, typical of series-elastic drives


def _as_slice(indices: np.ndarray):
    """``indices`` as a slice when they are consecutive, else as they are."""
    if len(indices) and np.array_equal(indices, np.arange(indices[0], indices[0] + len(indices))):
        return slice(int(indices[0]), int(indices[0]) + len(indices))
    return indices


@dataclass(frozen=True)
class Proprioception:
    """What the robot's own sensors report at one instant (each sensor's declared noise included)."""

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

    def __init__(self, world: World, seed: int = 0, encoder_noise: float | None = None, pose: dict[str, float] | None = None,
                 sensor_noise: SensorNoise | None = None, actuator_time_constant: float = ACTUATOR_TIME_CONSTANT):
        """``sensor_noise`` overrides the world's ``sensor_noise`` when given, and ``encoder_noise`` (rad) then
        overrides just the encoders' white noise. ``actuator_time_constant`` (s, >= 0; 0: no lag) is the drives'
        torque-loop time constant T_a (see :meth:`step`).

        All noise is drawn from ``seed``: the joint encoders' and velocity sensors' white noise from ``self.rng``
        (``default_rng(seed)``, the stream of earlier versions); the biases, once, from ``default_rng([seed, 1])``;
        the pelvis IMU's accelerometer and orientation from ``[seed, 2]``; the other IMU and F/T channels from
        ``[seed, 3]`` (so a run whose IMUs and F/T cells are exact reads its joints as before).
        """
        if not math.isfinite(actuator_time_constant) or actuator_time_constant < 0:
            raise ValueError(f"actuator_time_constant must be a finite time >= 0 s (0: no lag), got {actuator_time_constant!r}")
        self.world = world
        self.model, self.data = world.compile()
        self.rng = np.random.default_rng(seed)
        noise = world.sensor_noise if sensor_noise is None else sensor_noise
        if not isinstance(noise, SensorNoise):
            raise TypeError(f"sensor_noise must be a SensorNoise, got {type(noise).__name__}")
        self.sensor_noise: SensorNoise = noise if encoder_noise is None else replace(noise, encoder=float(encoder_noise))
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
        self.actuator_time_constant = float(actuator_time_constant)
        self._actuator_alpha = -math.expm1(-self.dt / self.actuator_time_constant) if self.actuator_time_constant > 0 else 1.0
        # the encoders' and velocity sensors' noise, drawn NOISE_BLOCK steps at a time (the same stream, in the same
        # order, as one draw per channel per step)
        self._noise_scale = np.array([s for s in (self.encoder_noise, self.velocity_noise) if s > 0])[:, None]
        self._noise_block = np.empty((0, len(self._noise_scale), len(self.joints)))
        self._noise_row = 0
        self._encoder_row = 0 if self.encoder_noise > 0 else None  # the rows of a step's noise: encoders, velocities
        self._velocity_row = (1 if self.encoder_noise > 0 else 0) if self.velocity_noise > 0 else None
        self._init_sensor_noise(seed)
        self.reset(pose)

    def _init_sensor_noise(self, seed) -> None:
        """Each channel's bias, drawn once (a standard normal per component scaled by its σ_b, in a fixed order, so
        that one channel's bias does not depend on another's σ_b), and the IMU and F/T cells' noise streams."""
        noise, bias_rng, n = self.sensor_noise, np.random.default_rng([seed, 1]), len(self.joints)

        def bias(kind: str, size: int = 3) -> np.ndarray:
            return getattr(noise, f"{kind}_bias") * bias_rng.standard_normal(size)

        self._encoder_bias, self._velocity_bias = bias("encoder", n), bias("velocity", n)
        self._joint_biased = bool(noise.encoder_bias or noise.velocity_bias)
        self._pelvis_imu_noise = NoiseStream(np.random.default_rng([seed, 2]), noise,
                                             [("accelerometer", bias("accelerometer")), ("orientation", bias("orientation"))],
                                             NOISE_BLOCK)
        others = [("gyro", bias("gyro")), ("orientation", bias("orientation")), ("gyro", bias("gyro"))]  # pelvis, torso, torso
        for _ in self.sides:
            others += [("force", bias("force")), ("torque", bias("torque"))]
        self._other_noise = NoiseStream(np.random.default_rng([seed, 3]), noise, others, NOISE_BLOCK)
        names = ["pelvis_imu:gyro", "torso_imu:orientation", "torso_imu:gyro"]
        names += [f"{s}_foot_ft:{kind}" for s in self.sides for kind in ("force", "torque")]
        self._other_sensors = [self._sensor[name] for name in names]  # (their slices, in the noise's order)
        self._vision_rng = np.random.default_rng([seed, 4])

    @property
    def encoder_noise(self) -> float:
        """rad, the joint encoders' white-noise standard deviation."""
        return self.sensor_noise.encoder

    @property
    def velocity_noise(self) -> float:
        """rad/s, the joint velocity sensors' white-noise standard deviation."""
        return self.sensor_noise.velocity

    # -- set-up -------------------------------------------------------------------------------------------------
    def reset(self, pose: dict[str, float] | None = None) -> None:
        """Put the robot at the world's start in ``pose`` (default: nominal stance), lowest point on the ground; the
        drives apply no torque yet."""
        mujoco.mj_resetData(self.model, self.data)
        self._applied = np.zeros(len(self.joints))
        self._work, self._at_limit = np.zeros(len(self.joints)), np.zeros(len(self.joints), bool)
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

    def place_object(self, joint: str, position) -> None:
        """Put a free object (its free joint ``joint``) at ``position`` before the run starts: a task's initial
        condition, refused once the simulation has begun."""
        if self.data.time > 0:
            raise RuntimeError(f"place_object({joint!r}): only before the run starts (t = {self.data.time:.3f} s)")
        adr = self.model.joint(joint).qposadr[0]
        self.data.qpos[adr:adr + 3] = position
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
        """The exact reading of MuJoCo sensor ``name`` (ground truth, without the declared noise)."""
        try:
            return self.data.sensordata[self._sensor[name]].copy()
        except KeyError:
            raise KeyError(f"no sensor {name!r}; known: {', '.join(self._sensor)}") from None

    def see(self, geom: str) -> np.ndarray:
        """Where the head camera sees the object ``geom`` (a world geom's name): its centre relative to the pelvis,
        in the pelvis frame (the camera's pose on the body known from the torso's encoders), with the declared
        vision noise (``SensorNoise.vision``, white per axis, from the run's seed)."""
        try:
            world = self.data.geom(geom).xpos
        except KeyError:
            raise KeyError(f"no object {geom!r} in world {self.world.name!r}") from None
        centre = self.data.xmat[self._pelvis].reshape(3, 3).T @ (world - self.data.xpos[self._pelvis])
        sigma = self.sensor_noise.vision
        return centre + sigma * self._vision_rng.standard_normal(3) if sigma > 0 else centre

    def sense_pelvis_imu(self) -> tuple[np.ndarray, np.ndarray]:
        """The pelvis IMU's accelerometer (proper acceleration, IMU frame) and orientation (w, x, y, z), each with
        its bias and white noise (:mod:`aihgm.sim.sensors`): what the 500 Hz loop hands the estimator between the
        walker's ticks (by cached slices; the noise drawn NOISE_BLOCK samples at a time)."""
        d = self.data.sensordata
        accelerometer = d[self._imu_accelerometer].copy()
        if not self._pelvis_imu_noise.active:
            return accelerometer, d[self._imu_orientation].copy()
        accelerometer_noise, rotation = self._pelvis_imu_noise()
        accelerometer += accelerometer_noise
        return accelerometer, _rotated(d[self._imu_orientation], rotation)

    def record_pelvis_imu(self, row: np.ndarray) -> None:
        """The pelvis IMU's exact accelerometer (3) and orientation (4) into ``row`` (7,), for
        :meth:`sensed_pelvis_imu` to add the noise to a tick's samples at once (the 500 Hz path's cheaper form)."""
        d = self.data.sensordata
        row[:3] = d[self._imu_accelerometer]
        row[3:] = d[self._imu_orientation]

    def sensed_pelvis_imu(self, rows: np.ndarray) -> np.ndarray:
        """Rows recorded by :meth:`record_pelvis_imu` (k, 7), with the noise and bias the IMU adds: the same draws, in
        the same order, as ``k`` calls of :meth:`sense_pelvis_imu` (equal to rounding)."""
        if not self._pelvis_imu_noise.active or not len(rows):
            return rows
        accelerometer_noise, rotation = self._pelvis_imu_noise.take(len(rows))
        out = np.empty_like(rows)
        out[:, :3] = rows[:, :3] + accelerometer_noise
        out[:, 3:] = quaternion_products(rows[:, 3:], rotation)
        return out

    def sense_joints(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint encoders and velocity sensors, each with its white noise: what the 500 Hz joint level reads."""
        d = self.data
        if self._noise_row == len(self._noise_block):
            self._noise_block = self.rng.normal(0.0, self._noise_scale, (NOISE_BLOCK, *self._noise_block.shape[1:]))
            self._noise_row = 0
        noise = self._noise_block[self._noise_row]
        self._noise_row += 1
        q, dq = d.qpos[self._qpos_at], d.qvel[self._qvel_at]
        q = q + noise[self._encoder_row] if self._encoder_row is not None else q.copy()
        dq = dq + noise[self._velocity_row] if self._velocity_row is not None else dq.copy()
        if self._joint_biased:
            q += self._encoder_bias
            dq += self._velocity_bias
        return q, dq

    def sense(self) -> Proprioception:
        """Everything proprioceptive, each sensor with its declared noise: the encoders drawn as in
        :meth:`sense_joints`, the pelvis accelerometer and orientation as in :meth:`sense_pelvis_imu`, then the
        gyros, the torso orientation and the foot force/torque."""
        d = self.data
        q, dq = self.sense_joints()
        pelvis_accelerometer, pelvis_orientation = self.sense_pelvis_imu()
        data = d.sensordata
        if self._other_noise.active:
            sensed = [_rotated(data[at], e) if len(e) == 4 else data[at] + e
                      for at, e in zip(self._other_sensors, self._other_noise())]
        else:
            sensed = [data[at].copy() for at in self._other_sensors]
        pelvis_gyro, torso_orientation, torso_gyro = sensed[:3]
        return Proprioception(
            time=float(d.time), q=q, dq=dq,
            pelvis_orientation=pelvis_orientation, pelvis_gyro=pelvis_gyro, pelvis_accelerometer=pelvis_accelerometer,
            torso_orientation=torso_orientation, torso_gyro=torso_gyro,
            foot_force={s: sensed[3 + 2 * i] for i, s in enumerate(self.sides)},
            foot_torque={s: sensed[4 + 2 * i] for i, s in enumerate(self.sides)},
        )

    # -- acting -------------------------------------------------------------------------------------------------
    def step(self, torque: np.ndarray) -> None:
        r"""Command joint torques τ_d (``self.joints`` order) for one 2 ms step.

        The series-elastic drives' closed torque loop follows the command as a first-order lag of time constant
        T_a (``actuator_time_constant``): τ̇ = (τ_d − τ)/T_a, discretised exactly for a command held over the step,

        .. math:: \tau_{k+1} = \tau_k + (1 - e^{-\Delta t/T_a})(\tau_d - \tau_k),

        (T_a = 0: τ_{k+1} = τ_d), clipped at the effort limit; at or beyond the joint's velocity limit the drive
        delivers no torque that would speed the joint up further (the motor's torque-speed limit). What it
        delivers, τ_{k+1} (:attr:`applied_torque`), is the lag's state for the next step.
        """
        torque = np.asarray(torque, dtype=float)
        if torque.shape != self._applied.shape:
            raise ValueError(f"torque must have shape ({len(self.joints)},) for joints {self.joints}, got {torque.shape}")
        if math.isnan(torque.dot(self._zero_torque)):  # 0·τ is NaN exactly when some τ is NaN or ±inf
            raise ValueError("torque contains NaN or inf")
        applied, work = self._applied, self._work  # (in place, without NumPy's wrappers: this runs at 500 Hz)
        if self._actuator_alpha != 1.0:  # τ ← τ + α (τ_d − τ)
            np.subtract(torque, applied, out=work)
            work *= self._actuator_alpha
            applied += work
        else:
            applied[:] = torque
        np.minimum(applied, self.effort, out=applied)
        np.maximum(applied, self._negative_effort, out=applied)
        speed = self.data.qvel[self._qvel_at]
        at_limit = np.greater_equal(np.abs(speed, out=work), self.velocity_limit, out=self._at_limit)
        if np.count_nonzero(at_limit):  # (cheaper than .any() at 500 Hz)
            applied[at_limit & (applied * speed > 0)] = 0.0
        self.data.ctrl[self._ctrl_at] = applied
        for mechanism in self.world.mechanisms:
            mechanism.update(self.model, self.data)
        mujoco.mj_step(self.model, self.data)

    @property
    def applied_torque(self) -> np.ndarray:
        """The torques the drives delivered over the last step, after the lag and the limits (a copy)."""
        return self._applied.copy()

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

    def pelvis_uprightness(self) -> float:
        """cos of :meth:`pelvis_tilt`: the pelvis z axis' vertical component (a plain float)."""
        return float(self.data.xmat[self._pelvis, 8])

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


def _rotated(q: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """q ⊗ ``rotation``, unit quaternions (w, x, y, z): unit to rounding (by MuJoCo: a NumPy product costs more)."""
    out = np.empty(4)
    mujoco.mju_mulQuat(out, q, rotation)
    return out
