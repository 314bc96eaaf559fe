r"""Level 1, the joint level (500 Hz): proprioceptive belief, impedance reflex, actuator current loop.

Per joint, each 2 ms tick:

1. **Belief** q̂ from the noisy encoders by a steady-state Kalman filter of a constant-velocity joint
   (prediction with the measured velocity, correction with gain ``K``),

   .. math:: \hat q_t = \hat q^-_t + K (y_t - \hat q^-_t),\qquad \hat q^-_t = \hat q_{t-1} + \Delta t\, \dot y_t ;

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
ENCODER_GAIN = 0.3  # steady-state Kalman gain for 1 mrad encoder noise and the velocity prediction


class JointLevel:
    """Stateful wrapper around the pure pieces, for the simulator loop (the joints' order is the simulator's)."""

    def __init__(self, joints: tuple[str, ...], effort: np.ndarray, dt: float = 0.002, gains: ImpedanceGains | None = None,
                 encoder_gain: float = ENCODER_GAIN, actuator_time_constant: float = ACTUATOR_TIME_CONSTANT):
        if not 0.0 < encoder_gain <= 1.0:
            raise ValueError(f"encoder_gain must be in (0, 1], got {encoder_gain}")
        if actuator_time_constant < 0:
            raise ValueError(f"actuator_time_constant must be >= 0, got {actuator_time_constant}")
        self.joints, self.effort, self.dt = tuple(joints), np.asarray(effort, float), dt
        self.gains = gains if gains is not None else default_gains(self.joints)
        self.encoder_gain = encoder_gain
        self.actuator_alpha = 1.0 - np.exp(-dt / actuator_time_constant) if actuator_time_constant > 0 else 1.0
        self.q_hat: np.ndarray | None = None
        self.dq_hat = np.zeros(len(self.joints))
        self.torque = np.zeros(len(self.joints))

    def update_belief(self, q_measured: np.ndarray, dq_measured: np.ndarray) -> None:
        if self.q_hat is None:
            self.q_hat = np.array(q_measured, dtype=float)
        else:
            predicted = self.q_hat + self.dt * dq_measured
            self.q_hat = predicted + self.encoder_gain * (q_measured - predicted)
        self.dq_hat = np.asarray(dq_measured, dtype=float)

    def step(self, q_measured: np.ndarray, dq_measured: np.ndarray, q_set: np.ndarray, feedforward: np.ndarray | None = None) -> np.ndarray:
        """One 500 Hz tick: belief update, reflex torque, actuator lag. Returns the torque the drives apply."""
        self.update_belief(q_measured, dq_measured)
        desired = impedance_torque(q_set, self.q_hat, self.dq_hat, self.gains.kp, self.gains.kd, self.effort)
        if feedforward is not None:
            desired = np.clip(desired + feedforward, -self.effort, self.effort)
        self.torque = self.torque + self.actuator_alpha * (desired - self.torque)
        return self.torque

    def proprioceptive_error(self, q_set: np.ndarray) -> np.ndarray:
        """The prediction error the reflex acts on, q_d − q̂ (for read-outs)."""
        return q_set - self.q_hat
