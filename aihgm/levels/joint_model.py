r"""The joint level written as an explicit generative model (:mod:`aihgm.model`), its reflex as the policy prior.

For joints :math:`j`, state :math:`x = (q, \dot q)`, each 2 ms tick (semi-implicit Euler, inertia :math:`M_{jj}`
from Pinocchio at the nominal pose, viscous damping :math:`b`):

.. math::

    \dot q_t = (1 - \tfrac{\Delta t\, b}{M})\dot q_{t-1} + \tfrac{\Delta t}{M}\,\tau_{t-1} + \epsilon,\qquad
    q_t = q_{t-1} + \Delta t\,\dot q_t,

    y_t = q_t + \nu,\ \nu \sim N(0, \sigma^2) \quad\text{(encoders)},\qquad
    \tau_t \sim N\big(\operatorname{clip}(K_p (q_d - q_t) - K_d \dot q_t),\ \Pi_\tau^{-1}\big),

where :math:`q_d` is the descending context — the stability level's action, held for its period. The policy
prior is the impedance reflex wrapped as a narrow Gaussian (a component with a declared precision): the same law
:func:`aihgm.components.impedance.impedance_torque` the simulator loop runs, here in JAX.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pinocchio as pin

from aihgm.body.pinocchio_model import belief_configuration, joint_indices, load_pinocchio
from aihgm.body.valkyrie_table import JOINT_DAMPING, JOINTS, NOMINAL_POSE
from aihgm.components.impedance import default_gains, impedance_torque
from aihgm.model import Continuous, GaussianPrior, Level, LinearGaussianLikelihood, LinearGaussianTransition
from aihgm.model.policies import ComponentPolicy


class ImpedanceReflex:
    """τ = clip(K_p (q_d − q) − K_d q̇, ±τ_max) as a JAX component: ``(belief, context) -> torque``."""

    def __init__(self, kp, kd, effort):
        self.kp, self.kd, self.effort = (jnp.asarray(v, dtype=float) for v in (kp, kd, effort))

    def __call__(self, belief, context):
        n = self.kp.shape[0]
        x = jnp.asarray(belief["x"])
        return impedance_torque(jnp.asarray(context["q_set"]), x[:n], x[n:], self.kp, self.kd, self.effort)


def joint_inertia(joints: tuple[str, ...]) -> np.ndarray:
    """Diagonal of the joint-space inertia (with rotor armature) at the nominal pose, from Pinocchio's CRBA."""
    model, data = load_pinocchio()
    q = belief_configuration(model, tuple(NOMINAL_POSE), list(NOMINAL_POSE.values()))
    inertia = pin.crba(model, data, q)
    return np.array([inertia[i, i] for i in joint_indices(model, joints)[1]])


def joint_level(joints: tuple[str, ...], dt: float = 0.002, encoder_noise: float = 1e-3, torque_precision: float = 1e2,
                process_precision: float = 1e6, name: str = "joint") -> Level:
    """Level 1 for ``joints``: sees ``encoders``, acts ``torque``, takes ``q_set`` from the level above."""
    n = len(joints)
    effort = {j.name: j.effort for j in JOINTS}
    mass = joint_inertia(tuple(joints))
    gains = default_gains(tuple(joints))
    eye = np.eye(n)
    decay = np.diag(1.0 - dt * JOINT_DAMPING / mass)
    F = np.block([[eye, dt * decay], [np.zeros((n, n)), decay]])  # q_t = q + dt·q̇_t, with q̇_t from the line below
    G = np.vstack([dt**2 * np.diag(1 / mass), dt * np.diag(1 / mass)])
    nominal = np.array([NOMINAL_POSE[j] for j in joints])
    return Level(
        name,
        states=[Continuous("x", 2 * n)],
        actions=[Continuous("torque", n)],
        transitions={"x": LinearGaussianTransition("x", F=F, precision=process_precision, inputs={"torque": G})},
        initial_states={"x": GaussianPrior(np.concatenate([nominal, np.zeros(n)]), 1e4)},
        policies={"torque": ComponentPolicy(ImpedanceReflex(gains.kp, gains.kd, [effort[j] for j in joints]),
                                            precision=torque_precision, belief=("x",), context=("q_set",))},
        sees=[Continuous("encoders", n)],
        likelihoods={"encoders": LinearGaussianLikelihood({"x": np.hstack([eye, np.zeros((n, n))])},
                                                          precision=1.0 / encoder_noise**2)},
    )
