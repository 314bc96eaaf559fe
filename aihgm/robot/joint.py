r"""The joint level's fast form: its Kalman filter and reflex on the 2 ms path, in NumPy.

The joint level of :func:`aihgm.robot.model.valkyrie_hierarchy` is linear-Gaussian and block-diagonal: every joint
has the same 2×2 model, :math:`x = (q, \dot q)`, :math:`F = [[1, \Delta t], [0, 1]]`, diagonal process noise
:math:`\mathrm{diag}(\sigma_{qp}^2, \sigma_{vp}^2)`, and it sees its encoder and its velocity sensor directly
(:math:`H = I`, :math:`R = \mathrm{diag}(\sigma_y^2, \sigma_v^2)`). Inverting it by message passing is therefore one
Kalman filter per joint with a covariance common to all joints (the same recursion as
:func:`aihgm.messages.gaussian.kalman_predict` / :func:`~aihgm.messages.gaussian.kalman_update`):

.. math:: m^- = F m,\quad P^- = F P F^\top + Q,\quad S = P^- + R,\quad K = P^- S^{-1},\quad
          \varepsilon = y - m^-,\quad m = m^- + K\varepsilon,\quad P = (I - K) P^-,

the 2×2 recursion in plain floats once per tick (until it has converged) and the means as 23-vectors.
``tests/robot/test_joint.py`` checks it against the JAX form (:class:`aihgm.messages.HierarchicalAgent` on the same
level) to 1e-6.

Read-outs are those of :mod:`aihgm.messages.level_gaussian`, summed over joints: the free energy
:math:`F = \mathrm{KL}[q \| N(m^-, P^-)] - \sum_m E_q \ln N(y_m; H_m x, R_m)` (complexity − accuracy), the
prediction errors :math:`\varepsilon_m` and the precision-weighted :math:`\Pi_m \varepsilon_m` per modality. On the
2 ms path only the innovations are stored; :meth:`JointBelief.readouts` computes the rest for the whole run at once.
"""

from __future__ import annotations

import math

import numpy as np

from aihgm.lesions.lesions import ScaledComponent
from aihgm.model import HierarchicalModel
from aihgm.robot.model import JOINT

ACTUATOR_TIME_CONSTANT = 0.004  # s: the drives' torque lag the joint level models (the simulator's drives)

_LOG2PI = math.log(2.0 * math.pi)


def _uniform(value, n: int, where: str) -> float:
    """A precision given as a scalar or as n equal values, as one float (the fast form needs every joint alike)."""
    v = np.broadcast_to(np.asarray(value, float), (n,)) if np.ndim(value) < 2 else None
    if v is None or not np.allclose(v, v[0], rtol=0, atol=0):
        raise ValueError(f"{where}: the 500 Hz joint level needs the same precision for every joint "
                         "(scale the precision as a whole)")
    return float(v[0])


def reflex_parameters(model: HierarchicalModel) -> tuple[np.ndarray, np.ndarray, float]:
    """(K_p, effort, gain) of the joint level's reflex component; ``gain`` is that of a scaled (or cut: 0)
    component, whose torque is the reflex's times ``gain``."""
    component = model.get(f"{JOINT}/component/torque")
    gain = 1.0
    while isinstance(component, ScaledComponent):
        gain *= float(component.factor)
        component = component.component
    return component.kp, component.effort, gain


class JointBelief:
    """The joint level's belief, updated every physics step (``update``), with its innovations kept for read-outs."""

    def __init__(self, model: HierarchicalModel, capacity: int):
        lv = model.level(JOINT)
        transition = lv.transitions["x"]
        n = lv.factors["x"].dim // 2
        self.n = n
        self.dt = float(np.asarray(transition.weights["x"])[0, n])
        process = np.broadcast_to(np.asarray(transition.precision, float), (2 * n,))
        self.Q = (1.0 / _uniform(process[:n], n, "joint/precision/x"), 1.0 / _uniform(process[n:], n, "joint/precision/x"))
        self.pi_y = _uniform(lv.likelihoods["encoders"].precision, n, "joint/precision/encoders")
        self.pi_v = _uniform(lv.likelihoods["velocity"].precision, n, "joint/precision/velocity")
        initial = lv.initial_states["x"]
        p0 = np.broadcast_to(np.asarray(initial.precision, float), (2 * n,))
        self._initial_mean = np.broadcast_to(np.asarray(initial.offset, float), (2 * n,)).copy()
        self._P0 = (1.0 / _uniform(p0[:n], n, "joint/initial/x/precision"), 0.0,
                    1.0 / _uniform(p0[n:], n, "joint/initial/x/precision"))
        self.x = self._initial_mean.reshape(2, n).copy()  # the posterior mean, rows q̂ and q̂̇
        self.q, self.dq = self.x[0], self.x[1]  # (views)
        self.P: tuple[float, float, float] | None = None  # (P_qq, P_qv, P_vv) of the posterior
        self.K = (0.0, 0.0, 0.0, 0.0)
        self.converged = False
        self.ticks = 0
        self.innovations = np.zeros((capacity, 2, n))  # ε_q, ε_v per tick
        self._scratch, self._tmp, self._gain_step = np.zeros((2, n)), np.zeros(n), np.zeros((2, n))
        self.covariances: list[tuple] = []  # (prior, posterior) per tick until the recursion converged

    def _covariance_step(self) -> None:
        if self.P is None:
            a, b, d = self._P0
        else:  # P⁻ = F P Fᵀ + Q
            pqq, pqv, pvv = self.P
            dt = self.dt
            a = pqq + 2 * dt * pqv + dt * dt * pvv + self.Q[0]
            b = pqv + dt * pvv
            d = pvv + self.Q[1]
        ry, rv = 1.0 / self.pi_y, 1.0 / self.pi_v
        s00, s01, s11 = a + ry, b, d + rv  # S = P⁻ + R
        det = s00 * s11 - s01 * s01
        i00, i01, i11 = s11 / det, -s01 / det, s00 / det
        k00, k01 = a * i00 + b * i01, a * i01 + b * i11  # K = P⁻ S⁻¹
        k10, k11 = b * i00 + d * i01, b * i01 + d * i11
        post = ((1 - k00) * a - k01 * b, (1 - k00) * b - k01 * d, -k10 * b + (1 - k11) * d)  # (I − K) P⁻
        post = (post[0], 0.5 * (post[1] + ((1 - k11) * b - k10 * a)), post[2])
        if self.P is not None and all(abs(x - y) <= 1e-13 * max(abs(y), 1e-300) for x, y in zip(post, self.P)):
            self.converged = True
        self.P, self.K = post, (k00, k01, k10, k11)
        self._K = np.array([[k00, k01], [k10, k11]])
        if not self.converged:
            self.covariances.append(((a, b, d), post, self.K))

    def update(self, y_q: np.ndarray, y_v: np.ndarray) -> None:
        """One tick: predict (from the initial prior on the first tick), correct with the encoders and velocities.
        (In place, on preallocated rows: this runs every 2 ms.)"""
        if not self.converged:
            self._covariance_step()
        x = self.x
        e = self.innovations[self.ticks] if self.ticks < len(self.innovations) else self._scratch
        if self.ticks:  # q⁻ = q + Δt q̇ (q̇⁻ = q̇)
            np.multiply(x[1], self.dt, out=self._tmp)
            x[0] += self._tmp
        np.subtract(y_q, x[0], out=e[0])
        np.subtract(y_v, x[1], out=e[1])
        x += np.matmul(self._K, e, out=self._gain_step)  # m = m⁻ + K ε
        self.ticks += 1

    def readouts(self) -> dict[str, np.ndarray]:
        """Per tick: free energy, complexity, accuracy (per modality too), and the prediction errors per modality,
        raw and precision-weighted (the quantities of :meth:`aihgm.messages.level_gaussian.GaussianLevel.readouts`,
        summed over joints)."""
        T = min(self.ticks, len(self.innovations))
        e = self.innovations[:T]
        out = {}
        m = min(len(self.covariances), T)  # ticks before the covariance converged, each with its own constants
        for k in range(m):
            for key, value in _tick_readouts(*self.covariances[k], e[k, 0], e[k, 1], self.pi_y, self.pi_v).items():
                out.setdefault(key, np.zeros(T))[k] = value
        if T > m:  # the rest share the converged constants
            rest = _tick_readouts(self._steady_prior(), self.P, self.K, e[m:, 0], e[m:, 1], self.pi_y, self.pi_v, axis=1)
            for key, value in rest.items():
                out.setdefault(key, np.zeros(T))[m:] = value
        out["errors/encoders"], out["errors/velocity"] = e[:, 0], e[:, 1]
        out["weighted_errors/encoders"], out["weighted_errors/velocity"] = self.pi_y * e[:, 0], self.pi_v * e[:, 1]
        return out

    def _steady_prior(self) -> tuple[float, float, float]:
        pqq, pqv, pvv = self.P
        dt = self.dt
        return (pqq + 2 * dt * pqv + dt * dt * pvv + self.Q[0], pqv + dt * pvv, pvv + self.Q[1])


def _tick_readouts(prior, post, K, e_q, e_v, pi_y, pi_v, axis=None) -> dict:
    """Free energy terms of one tick (or of many ticks sharing the covariances), summed over joints."""
    a, b, d = prior
    pqq, pqv, pvv = post
    det_prior = a * d - b * b
    det_post = pqq * pvv - pqv * pqv
    i00, i01, i11 = d / det_prior, -b / det_prior, a / det_prior  # (P⁻)⁻¹
    k00, k01, k10, k11 = K
    dq, dv = k00 * e_q + k01 * e_v, k10 * e_q + k11 * e_v  # posterior − prior mean
    n = np.shape(e_q)[-1]
    trace = i00 * pqq + 2 * i01 * pqv + i11 * pvv
    complexity = 0.5 * (n * (trace - 2 + math.log(det_prior) - math.log(det_post))
                        + np.sum(i00 * dq * dq + 2 * i01 * dq * dv + i11 * dv * dv, axis=axis))
    rq, rv = e_q - dq, e_v - dv  # posterior prediction errors
    acc_y = -0.5 * (pi_y * np.sum(rq * rq, axis=axis) + n * pi_y * pqq) + 0.5 * n * (math.log(pi_y) - _LOG2PI)
    acc_v = -0.5 * (pi_v * np.sum(rv * rv, axis=axis) + n * pi_v * pvv) + 0.5 * n * (math.log(pi_v) - _LOG2PI)
    accuracy = acc_y + acc_v
    return {"free_energy": complexity - accuracy, "complexity": complexity, "accuracy": accuracy,
            "accuracy/encoders": acc_y, "accuracy/velocity": acc_v}


class ReflexArc:
    r"""The joint level's policy on the 2 ms path: the impedance reflex
    (:func:`aihgm.messages.gaussian.reflex_torque`) about the descending set point's first-order hold, then the
    joint level's model of its drives inverted.

    For a command (q_set, q̇_set, τ_ff, K_d) held over the stability period T, at time t into it,

    .. math:: 	au_d = g\,[K_p (q_{set} - \dot q_{set}(T - t) - \hat q) + K_d (\dot q_{set} - \hat{\dot q}) + 	au_{ff}],

    with the reflex component's gain g (a lesion's scale). The drives follow a command as a first-order lag,
    :math:`	au_a \leftarrow 	au_a + lpha(	au_c - 	au_a)`, :math:`lpha = 1 - e^{-\Delta t/T_a}`; the joint level
    predicts its drives' torque (an efference copy) and sends the command that brings it to τ_d in one step,
    :math:`	au_c = 	au_a + (	au_d - 	au_a)/lpha`, within the effort limit (then the lag shows). Measured: without
    this the walker, tuned on a lag-free plant, caught the seed's push from the front 2/10 times instead of 9/10.
    ``tests/robot/test_robot_joint.py`` checks τ_d against :func:`~aihgm.messages.gaussian.reflex_torque`.
    """

    def __init__(self, kp: np.ndarray, effort: np.ndarray, gain: float, dt: float,
                 actuator_time_constant: float = ACTUATOR_TIME_CONSTANT):
        self.kp, self.effort, self.gain = np.asarray(kp, float), np.asarray(effort, float), float(gain)
        self._negative_effort = -self.effort
        self.alpha = 1.0 - math.exp(-dt / actuator_time_constant) if actuator_time_constant > 0 else 1.0
        self.applied = np.zeros(len(self.kp))  # the drives' torque as the joint level predicts it
        self._base = self._slope = self._gains = None
        self._carry = 1.0 - 1.0 / self.alpha  # τ_c = τ_d/α + (1 − 1/α) τ_a
        self._feedback = np.zeros((2, len(self.kp)))
        self._tau, self._work = np.zeros(len(self.kp)), np.zeros(len(self.kp))

    def hold(self, q_set: np.ndarray, dq_set: np.ndarray, tau_ff: np.ndarray, kd: np.ndarray) -> None:
        """A new descending command: τ_d = g (base − (T − t) slope − K_p q̂ − K_d q̂̇), with base and slope fixed; the
        drives' inverse folded in, τ_c = τ_d/α + (1 − 1/α) τ_a, as scaled copies of the same terms."""
        scale = self.gain / self.alpha
        self._base = scale * (self.kp * q_set + kd * dq_set + tau_ff)
        self._slope = scale * self.kp * dq_set
        self._gains = scale * np.stack([self.kp, np.asarray(kd, float)])  # (2, n): on the rows q̂, q̂̇

    def command(self, x: np.ndarray, remaining: float) -> np.ndarray:
        """The torque command to the drives for the belief ``x`` (rows q̂, q̂̇), ``remaining`` = T − t seconds of the
        command's hold. (The array is reused: valid until the next call.)"""
        tau, feedback = self._tau, self._feedback
        if remaining > 0.0:
            np.multiply(self._slope, -remaining, out=tau)
            tau += self._base
        else:
            tau[:] = self._base
        np.multiply(self._gains, x, out=feedback)
        tau -= feedback[0]
        tau -= feedback[1]
        if self.alpha != 1.0:
            np.multiply(self.applied, self._carry, out=self._work)
            tau += self._work
        np.minimum(tau, self.effort, out=tau)
        np.maximum(tau, self._negative_effort, out=tau)
        if self.alpha != 1.0:  # τ_a ← (1 − α) τ_a + α τ_c
            self.applied *= 1.0 - self.alpha
            np.multiply(tau, self.alpha, out=self._work)
            self.applied += self._work
        return tau

    def desired(self, x: np.ndarray, remaining: float) -> np.ndarray:
        """τ_d itself (before the drives' inverse and limit), for read-outs and tests."""
        tau = self._base - remaining * self._slope if remaining > 0.0 else self._base.copy()
        tau -= (self._gains * x).sum(axis=0)
        return tau * self.alpha
