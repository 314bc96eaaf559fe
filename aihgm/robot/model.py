r"""Valkyrie as one explicit hierarchical generative model: the seed's three levels, declared with :mod:`aihgm.model`.

.. code-block:: text

    planning   0.5 Hz  task (categorical: the command)       sees: command               acts: goal
       │ goal (held 2 s)
    stability   25 Hz  com (LIPM: c, ċ), zmp                 sees: leg_odometry,          acts: legs, arms
       │ legs → q_set, dq_set, tau_ff, kd (held 40 ms)           imu_acceleration, joint_state (ascending)
    joint      500 Hz  x = (q, q̇) per joint                  sees: encoders, velocity     acts: torque

**Joint level** (period 1, 2 ms). Per joint a constant-velocity state with unmodelled acceleration :math:`\sigma_a`,

.. math:: x_t = \begin{pmatrix}1 & \Delta t\\ 0 & 1\end{pmatrix} x_{t-1} + w,\quad
          w \sim N\!\big(0, \operatorname{diag}(\sigma_a^2 \Delta t^4/4,\ \sigma_a^2 \Delta t^2)\big),
          \qquad y^{enc}_t = q_t + v,\ \ y^{vel}_t = \dot q_t + v',

with the encoders' and velocity sensors' precisions :math:`1/\sigma_y^2`, :math:`1/\sigma_v^2` (the simulator's
declared :class:`~aihgm.sim.sensors.SensorNoise`). Its policy prior is the impedance reflex,
:math:`\tau = K_p (q_d - \hat q) + K_d (\dot q_d - \hat{\dot q}) + \tau_{ff}` (:class:`ImpedanceReflex`), about the set
point the stability level sends down; the drives' torque lag is physics and lives in the simulator.

**Stability level** (period 20, 40 ms). Its Gaussian factors are the centre of mass in the linear inverted pendulum,
``com`` = :math:`(c_x, c_y, \dot c_x, \dot c_y)`, and the zero-moment point ``zmp`` :math:`p`. Over one tick T with
the ZMP held at the plan the policy sent (its own efference copy),

.. math:: \begin{pmatrix}c\\ \dot c\end{pmatrix}_k = \begin{pmatrix}\cosh\omega T & \sinh(\omega T)/\omega\\
          \omega\sinh\omega T & \cosh\omega T\end{pmatrix}\begin{pmatrix}c\\ \dot c\end{pmatrix}_{k-1}
          + \begin{pmatrix}1-\cosh\omega T\\ -\omega\sinh\omega T\end{pmatrix} p^{plan}_{k-1},\qquad p_k = p^{plan}_{k-1},

:math:`\omega = \sqrt{g/z_c}` (Kajita et al. 2001). It sees ``leg_odometry``, the CoM position and velocity that
forward kinematics of the ascending joint-state belief puts above the stance feet (contact switched by the foot F/T
sensors, the pelvis velocity fused with the IMU's accelerometer: :mod:`aihgm.robot.stability`), and
``imu_acceleration``, the pelvis accelerometer's horizontal acceleration in the world, predicted by the pendulum as
:math:`\ddot c = \omega^2 (c - p)`. A push is what this model cannot explain: its prediction error. Its policy
priors are host-side components (:class:`~aihgm.model.policies.HostPolicy`): ``legs`` (the walker, or a posture
hold) and ``arms`` (the minimum-jerk MPC with hand IK, or a hold).

**Planning level** (period 50, 2 s): a categorical ``task`` factor that, for stand, reach and walk, holds the command
given on the command line (its likelihood is the identity: the command is seen exactly).

Every precision, component and message is a named part (``aihgm model paths valkyrie-hierarchy``), so a lesion
(:mod:`aihgm.robot.lesions`) is a change of this model before the run.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from aihgm.body.valkyrie_table import JOINTS, NOMINAL_POSE
from aihgm.components.arm_ik import ARM_JOINTS
from aihgm.components.impedance import default_gains
from aihgm.messages.gaussian import reflex_torque
from aihgm.model import (
    Ascending, Categorical, CategoricalLikelihood, CategoricalPolicy, CategoricalPrior, CategoricalTransition,
    ComponentPolicy, Continuous, Descending, GaussianPrior, HierarchicalModel, Level, LinearGaussianLikelihood,
    LinearGaussianTransition,
)
from aihgm.model.policies import HostComponent, HostPolicy
from aihgm.sim.sensors import SensorNoise

JOINT, STABILITY, PLANNING = "joint", "stability", "planning"
STABILITY_PERIOD = 20  # joint ticks (2 ms) per stability tick: 25 Hz
PLANNING_PERIOD = 50  # stability ticks per planning tick: 0.5 Hz
COMMANDS = ("stand", "reach", "walk")
GRAVITY = 9.81
COM_HEIGHT = 1.0  # m, z_c of the pendulum (Valkyrie's CoM above the soles in the walking crouch)
ACCELERATION_STD = 50.0  # rad/s², a joint's unmodelled acceleration (the joint level's process noise)
# the stability level's noise (standard deviations): the CoM from leg kinematics, m and m/s, and the accelerometer
# against the pendulum (the pelvis is not the CoM), m/s², each before the sensors' own noise adds to it
# (:func:`stability_precisions`); the pendulum's unmodelled forces over a tick, m and m/s; the real ZMP about the
# planned one, m
LEG_ODOMETRY_STD = (0.002, 0.02)
IMU_ACCELERATION_STD = 0.5
LEG_LENGTH = 1.0  # m, from the pelvis to the sole: an encoder's error moves the CoM estimate by about this lever
COM_PROCESS_STD = (0.01, 0.1)
ZMP_STD = 0.03
ARM_JOINT_NAMES = ARM_JOINTS["right"] + ARM_JOINTS["left"]


class ImpedanceReflex:
    r"""The joint level's component: :func:`aihgm.messages.gaussian.reflex_torque` on the belief ``x = (q, q̇)``,
    ``(belief, context) -> torque``, about the set point ``q_set``, ``dq_set`` sent down with the feedforward
    ``tau_ff`` and the damping ``kd`` (the velocity's precision, which the stability level sets: a swinging leg is
    damped more). Its own parameters are the stiffness ``kp`` (the position's precision) and the drives' ``effort``."""

    def __init__(self, kp, effort):
        self.kp, self.effort = np.asarray(kp, float), np.asarray(effort, float)

    @property
    def params(self):
        return {"kp": self.kp}

    def __call__(self, belief, context):
        n = self.kp.shape[0]
        x = jnp.asarray(belief["x"])
        return reflex_torque(x[:n], x[n:], jnp.asarray(context["q_set"]), self.kp, jnp.asarray(context["kd"]),
                             self.effort, jnp.asarray(context["dq_set"]), jnp.asarray(context["tau_ff"]))

    def __repr__(self):
        return f"ImpedanceReflex({len(self.kp)} joints)"


def joint_process_std(dt: float, acceleration_std: float = ACCELERATION_STD) -> tuple[float, float]:
    """One joint's process noise over a tick, (position, velocity) standard deviations: σ_a Δt²/2 and σ_a Δt (an
    unmodelled acceleration σ_a, its position and velocity parts taken independent: a well-conditioned diagonal)."""
    return acceleration_std * dt**2 / 2, acceleration_std * dt


def lipm_transition(period: float, com_height: float = COM_HEIGHT) -> tuple[np.ndarray, np.ndarray]:
    """(A, b) of one axis of the pendulum over ``period`` with the ZMP held: [c, ċ]_k = A [c, ċ]_{k-1} + b p."""
    w = np.sqrt(GRAVITY / com_height)
    ch, sh = np.cosh(w * period), np.sinh(w * period)
    return np.array([[ch, sh / w], [w * sh, ch]]), np.array([1.0 - ch, -w * sh])


def legs_dim(n_joints: int) -> int:
    """The ``legs`` action: q_set, dq_set, tau_ff and kd for every joint, then the planned ZMP (x, y)."""
    return 4 * n_joints + 2


def split_legs(action, n_joints: int) -> dict:
    """The ``legs`` action's parts by name (the descending message to the joint level, and the planned ZMP)."""
    n = n_joints
    return {"q_set": action[:n], "dq_set": action[n:2 * n], "tau_ff": action[2 * n:3 * n], "kd": action[3 * n:4 * n],
            "zmp_plan": action[4 * n:4 * n + 2]}


def _precision(std: float, floor: float = 1e-6) -> float:
    """1/σ² of a sensor, an exact sensor (σ = 0) taken as σ = ``floor``."""
    return 1.0 / max(float(std), floor) ** 2


def joint_level(joints: tuple[str, ...], dt: float, noise: SensorNoise) -> Level:
    n = len(joints)
    eye = np.eye(n)
    F = np.kron(np.array([[1.0, dt], [0.0, 1.0]]), eye)  # x = (q_1..q_n, q̇_1..q̇_n)
    process = np.repeat(np.array(joint_process_std(dt)) ** -2.0, n)
    gains = default_gains(tuple(joints))
    effort = {j.name: j.effort for j in JOINTS}
    nominal = np.array([NOMINAL_POSE[j] for j in joints])
    initial_precision = np.concatenate([np.full(n, 1 / 0.1**2), np.full(n, 1.0)])  # vague: 0.1 rad, 1 rad/s
    return Level(
        JOINT,
        states=[Continuous("x", 2 * n)],
        actions=[Continuous("torque", n)],
        transitions={"x": LinearGaussianTransition("x", F=F, precision=process)},
        initial_states={"x": GaussianPrior(np.concatenate([nominal, np.zeros(n)]), initial_precision)},
        policies={"torque": ComponentPolicy(ImpedanceReflex(gains.kp, [effort[j] for j in joints]),
                                            precision=1e4, belief=("x",), context=("q_set", "dq_set", "tau_ff", "kd"))},
        sees=[Continuous("encoders", n), Continuous("velocity", n)],
        likelihoods={
            "encoders": LinearGaussianLikelihood({"x": np.hstack([eye, 0 * eye])}, precision=_precision(noise.encoder)),
            "velocity": LinearGaussianLikelihood({"x": np.hstack([0 * eye, eye])}, precision=_precision(noise.velocity)),
        },
    )


def stability_precisions(noise: SensorNoise) -> tuple[np.ndarray, float]:
    """The stability level's likelihood precisions: its model's error and the sensors' declared noise, added in
    variance. Leg odometry: (LEG_ODOMETRY_STD)² + (LEG_LENGTH · σ_encoder, LEG_LENGTH · σ_velocity)², per axis; the IMU's
    acceleration: IMU_ACCELERATION_STD² + σ_accelerometer² + σ_bias²."""
    position, velocity = LEG_ODOMETRY_STD
    odometry = np.array([position**2 + (LEG_LENGTH * noise.encoder) ** 2, velocity**2 + (LEG_LENGTH * noise.velocity) ** 2])
    imu = IMU_ACCELERATION_STD**2 + noise.accelerometer**2 + noise.accelerometer_bias**2
    return np.repeat(1.0 / odometry, 2), 1.0 / imu


def stability_level(n_joints: int, period: float, noise: SensorNoise, com_height: float = COM_HEIGHT) -> Level:
    A, b = lipm_transition(period, com_height)
    w2 = GRAVITY / com_height
    I2 = np.eye(2)
    na = legs_dim(n_joints)
    pick_zmp = np.zeros((2, na))
    pick_zmp[:, -2:] = I2
    com_process = np.repeat(np.array(COM_PROCESS_STD) ** -2.0, 2)
    odometry, imu = stability_precisions(noise)
    legs = HostComponent("legs", reads=("com", "zmp", "leg_odometry", "joint_state", "goal"),
                         doc="whole-body set points of the legs' policy (the walker, or a posture hold)")
    arms = HostComponent("arms", reads=("joint_state", "goal"),
                         doc="arm joint set points (minimum-jerk MPC + hand IK, or a hold)")
    return Level(
        STABILITY,
        states=[Continuous("com", 4), Continuous("zmp", 2)],
        actions=[Continuous("legs", na), Continuous("arms", len(ARM_JOINT_NAMES))],
        transitions={
            "com": LinearGaussianTransition("com", F=np.kron(A, I2), precision=com_process,
                                            inputs={"legs": np.kron(b[:, None], I2) @ pick_zmp}),
            "zmp": LinearGaussianTransition("zmp", F=np.zeros((2, 2)), precision=ZMP_STD**-2.0,
                                            inputs={"legs": pick_zmp}),
        },
        initial_states={"com": GaussianPrior(np.zeros(4), np.array([1e-2, 1e-2, 1.0, 1.0])),  # vague: 10 m, 1 m/s
                        "zmp": GaussianPrior(np.zeros(2), 1e-2)},
        policies={"legs": HostPolicy(legs, precision=1e4), "arms": HostPolicy(arms, precision=1e4)},
        sees=[Continuous("leg_odometry", 4), Continuous("imu_acceleration", 2), Continuous("joint_state", 2 * n_joints)],
        likelihoods={
            "leg_odometry": LinearGaussianLikelihood({"com": np.eye(4)}, precision=odometry),
            "imu_acceleration": LinearGaussianLikelihood({"com": np.hstack([w2 * I2, 0 * I2]), "zmp": -w2 * I2},
                                                         precision=imu),
        },
        period=STABILITY_PERIOD,
    )


def planning_level(commands: tuple[str, ...] = COMMANDS, command: str = "stand") -> Level:
    if command not in commands:
        raise ValueError(f"unknown command {command!r}; known: {', '.join(commands)}")
    n = len(commands)
    eye = np.eye(n)
    return Level(
        PLANNING,
        states=[Categorical("task", n, labels=tuple(commands))],
        actions=[Categorical("goal", n, labels=tuple(commands))],
        transitions={"task": CategoricalTransition(eye, ["task"])},
        initial_states={"task": CategoricalPrior(eye[commands.index(command)])},
        policies={"goal": CategoricalPolicy(eye, ["task"])},
        sees=[Categorical("command", n, labels=tuple(commands))],
        likelihoods={"command": CategoricalLikelihood(eye, ["task"])},
        period=PLANNING_PERIOD,
    )


def valkyrie_hierarchy(joints: tuple[str, ...] | None = None, dt: float = 0.002, noise: SensorNoise | None = None,
                       command: str = "stand", com_height: float = COM_HEIGHT, planning: Level | None = None) -> HierarchicalModel:
    """The three-level model of Valkyrie for ``joints`` (default: all 23; an amputee has fewer) at physics step
    ``dt``, its sensory precisions from ``noise`` (default: :class:`~aihgm.sim.sensors.SensorNoise`), the planning
    level holding ``command``, or a task's own planning level ``planning`` (its action ``goal`` goes down to the
    stability level: e.g. :func:`aihgm.robot.box_door_plan.box_door_planning_level`)."""
    from aihgm.body import JOINT_NAMES

    joints = tuple(JOINT_NAMES if joints is None else joints)
    known = {j.name for j in JOINTS}
    unknown = [j for j in joints if j not in known]
    if unknown:
        raise KeyError(f"unknown joint names: {', '.join(unknown)}")
    noise = SensorNoise() if noise is None else noise
    n = len(joints)
    joint = joint_level(joints, dt, noise)
    stability = stability_level(n, dt * STABILITY_PERIOD, noise, com_height)
    planning = planning_level(COMMANDS, command) if planning is None else planning
    down = Descending(STABILITY, JOINT, fn=lambda a: {k: v for k, v in split_legs(a["legs"], n).items() if k != "zmp_plan"},
                      outputs=[Continuous(k, n) for k in ("q_set", "dq_set", "tau_ff", "kd")])
    up = Ascending(JOINT, STABILITY, "joint_state", LinearGaussianLikelihood({"x": np.eye(2 * n)}, precision=1e6))
    return HierarchicalModel([joint, stability, planning], [down, up, Descending(PLANNING, STABILITY)])
