r"""Level 1, the joint level (500 Hz): proprioceptive belief, impedance reflex, actuator current loop.

Per joint, each 2 ms tick:

1. **Belief** q̂ by a steady-state Kalman filter fusing the noisy encoder y (std σ_y) with the noisy velocity
   sensor ẏ (std σ_v): the velocity predicts, the encoder corrects,

   .. math::

      \hat q^-_t = \hat q_{t-1} + \Delta t\, \dot y_t,\qquad \hat q_t = \hat q^-_t + K (y_t - \hat q^-_t),\qquad
      K = \frac{M}{M + \sigma_y^2},\quad M = \tfrac12\big(\sigma_p^2 + \sqrt{\sigma_p^4 + 4\sigma_p^2\sigma_y^2}\big),

   with the prediction's noise :math:`\sigma_p^2 = (\Delta t\,\sigma_v)^2 + (\tfrac12\Delta t^2 \sigma_a)^2` (velocity noise
   and unmodelled acceleration σ_a): M is the fixed point of the scalar Riccati recursion; q̂̇ = ẏ;

2. **Reflex**: the impedance law of the seed paper on the belief, plus any feedforward sent down with the set
   point (e.g. gravity compensation from the stability level),

   .. math:: \tau_d = K_p (q_d - \hat q) - K_d \dot{\hat q} + \tau_{ff};

3. **Actuator**: the seed's current loop :math:`I = K_{p2}(\tau_d - \tau) - K_{d2}\dot\tau` closes the torque loop
   of the series-elastic drive; we model its closed-loop effect as a first-order lag of time constant
   ``actuator_time_constant`` (``T_a``), :math:`\tau_{k+1} = \tau_k + (1 - e^{-\Delta t/T_a})(\tau_d - \tau_k)`,
   clipped at the effort limit.

K_p is a precision: it weighs the proprioceptive prediction error (q_d − q̂) that the reflex suppresses.
"""

from __future__ import annotations

import numpy as np

from aihgm.components.impedance import ImpedanceGains, default_gains, impedance_torque

ACTUATOR_TIME_CONSTANT = 0.004  # s: a torque bandwidth of ≈ 40 Hz, typical of series-elastic drives
ACCELERATION_STD = 50.0  # rad/s², unmodelled joint acceleration in the belief's prediction


def steady_state_gain(encoder_noise: float, velocity_noise: float, dt: float, acceleration_std: float = ACCELERATION_STD) -> float:
    """Steady-state Kalman gain K of the encoder correction (see the module docstring)."""
    if encoder_noise < 0 or velocity_noise < 0:
        raise ValueError(f"noise levels must be >= 0, got encoder {encoder_noise}, velocity {velocity_noise}")
    if encoder_noise == 0:
        return 1.0
    process = (dt * velocity_noise) ** 2 + (0.5 * dt**2 * acceleration_std) ** 2
    prior = 0.5 * (process + np.sqrt(process**2 + 4 * process * encoder_noise**2))
    return float(prior / (prior + encoder_noise**2))


class JointLevel:
    """Stateful wrapper around the pure pieces, for the simulator loop (the joints' order is the simulator's)."""

    def __init__(self, joints: tuple[str, ...], effort: np.ndarray, dt: float = 0.002, gains: ImpedanceGains | None = None,
                 encoder_noise: float = 1e-3, velocity_noise: float = 0.01,
                 actuator_time_constant: float = ACTUATOR_TIME_CONSTANT):
        """``encoder_noise``/``velocity_noise``: the sensors' standard deviations the belief is tuned for (pass the
        simulator's ``encoder_noise`` and ``velocity_noise``)."""
        encoder_gain = steady_state_gain(encoder_noise, velocity_noise, dt)
        if actuator_time_constant < 0:
            raise ValueError(f"actuator_time_constant must be >= 0, got {actuator_time_constant}")
        self.joints, self.effort, self.dt = tuple(joints), np.asarray(effort, float), dt
        self.gains = gains if gains is not None else default_gains(self.joints)
        self.encoder_gain = encoder_gain
        self.actuator_alpha = 1.0 - np.exp(-dt / actuator_time_constant) if actuator_time_constant > 0 else 1.0
        self.q_hat: np.ndarray | None = None
        self.dq_hat = np.zeros(len(self.joints))
        self.torque = np.zeros(len(self.joints))

    @classmethod
    def for_simulator(cls, sim, **kwargs) -> "JointLevel":
        """A joint level for ``sim``'s actuated joints, tuned to its sensors' noise."""
        return cls(sim.joints, sim.effort, dt=sim.dt, encoder_noise=sim.encoder_noise, velocity_noise=sim.velocity_noise, **kwargs)

    def update_belief(self, q_measured: np.ndarray, dq_measured: np.ndarray) -> None:
        if self.q_hat is None:
            self.q_hat = np.array(q_measured, dtype=float)
        else:
            predicted = self.q_hat + self.dt * dq_measured
            self.q_hat = predicted + self.encoder_gain * (q_measured - predicted)
        self.dq_hat = np.asarray(dq_measured, dtype=float)

    def reflex(self, q_set: np.ndarray, feedforward: np.ndarray | None = None) -> np.ndarray:
        """τ_d on the current belief: the policy prior's mean (:mod:`aihgm.levels.joint_model`) plus feedforward."""
        desired = impedance_torque(q_set, self.q_hat, self.dq_hat, self.gains.kp, self.gains.kd, self.effort)
        if feedforward is not None:
            desired = np.clip(desired + feedforward, -self.effort, self.effort)
        return desired

    def step(self, q_measured: np.ndarray, dq_measured: np.ndarray, q_set: np.ndarray, feedforward: np.ndarray | None = None) -> np.ndarray:
        """One 500 Hz tick: belief update, reflex torque, actuator lag. Returns the torque the drives apply."""
        self.update_belief(q_measured, dq_measured)
        self.torque = self.torque + self.actuator_alpha * (self.reflex(q_set, feedforward) - self.torque)
        return self.torque

    def proprioceptive_error(self, q_set: np.ndarray) -> np.ndarray:
        """The prediction error the reflex acts on, q_d − q̂ (for read-outs)."""
        return q_set - self.q_hat
