r"""The stability level's belief on the host, every 40 ms: what it sees, and its Kalman filter over the pendulum.

**What it sees** (the modalities of :func:`aihgm.robot.model.stability_level`):

- ``leg_odometry``: the CoM position and velocity that the legs put it at, from the ascending joint-state belief.
  The likelihood's mean is contact-switching leg kinematics (:class:`~aihgm.components.locomotion.BaseEstimator`):
  a foot the F/T sensors find loaded is anchored where it landed, the pelvis hangs from the anchored feet through
  forward kinematics of the joint belief (oriented by the pelvis IMU), and the pelvis velocity from the legs is fused
  with the IMU's accelerometer, which drives its transition (a Kalman filter; Bloesch et al. 2012);
- ``imu_acceleration``: the pelvis accelerometer's mean horizontal acceleration in the world over the tick,
  :math:`\frac{1}{T}\sum_i (R_i a_i + g)\,\delta t_i`.

**Its belief** over the declared factors ``com`` and ``zmp`` is the Kalman filter of the level's linear-Gaussian
model (the matrices read from the model, so a lesion of a precision reaches it): predict under the pendulum with the
ZMP the policy planned, correct with both modalities, and the read-outs of
:mod:`aihgm.messages.level_gaussian` (free energy = complexity − accuracy, prediction errors raw and
precision-weighted per modality), the read-outs computed by the JAX level itself
(:meth:`aihgm.messages.level_gaussian.GaussianLevel.readouts`, over the run at once). ``tests/robot/test_robot_runner.py``
checks the filter against the JAX level.

**What the legs' policy reads** is the base state the leg odometry senses (:meth:`StabilityBelief.update` returns it
with the read-outs), not the pendulum's posterior. Measured on the walking table's obstacle condition (three 5 kg
boxes, seeds 0–19): the walker acting on the posterior CoM caught 10/20 walks (14/20 with a pendulum prior so weak
that the posterior is within about 1 % of the odometry), acting on the odometry 16/20. The pendulum prior expects the
plan, so it explains part of a disturbance away and the catch comes late; the read-outs keep it, where it is what
makes a push surprising.
"""

from __future__ import annotations

import dataclasses

import jax
import numpy as np

from aihgm.components.locomotion import make_estimator
from aihgm.components.locomotion.leg_ik import RobotKinematics, quat_wxyz_to_matrix
from aihgm.components.locomotion.params import WalkParams
from aihgm.messages import LevelOptions
from aihgm.messages.level_gaussian import GaussianLevel
from aihgm.model import HierarchicalModel
from aihgm.robot.model import STABILITY

GRAVITY_VECTOR = np.array([0.0, 0.0, -9.81])


def _precision_matrix(precision, dim: int) -> np.ndarray:
    p = np.asarray(precision, float)
    return p if p.ndim == 2 else np.diag(np.broadcast_to(p, (dim,)))


@dataclasses.dataclass(frozen=True)
class LinearGaussianLevel:
    """A linear-Gaussian level's matrices, stacked over its factors: z_k = F z_{k-1} + B u_{k-1} + w, w ~ N(0, Q);
    y_m = H_m z + v_m, v_m ~ N(0, R_m) per modality; z_0 ~ N(m_0, P_0)."""

    factors: tuple[str, ...]
    F: np.ndarray
    B: dict  # input name -> matrix
    Q: np.ndarray
    H: dict  # modality -> matrix
    Pi: dict  # modality -> precision matrix
    m0: np.ndarray
    P0: np.ndarray

    @classmethod
    def of(cls, model: HierarchicalModel, name: str, modalities: tuple[str, ...]) -> "LinearGaussianLevel":
        lv = model.level(name)
        order = [f.name for f in lv.states]
        dims = {f.name: f.dim for f in lv.states}
        start = np.concatenate([[0], np.cumsum([dims[f] for f in order])])
        at = {f: slice(int(a), int(b)) for f, a, b in zip(order, start[:-1], start[1:])}
        d = int(start[-1])
        F, B = np.zeros((d, d)), {}
        Q, P0, m0 = np.zeros((d, d)), np.zeros((d, d)), np.zeros(d)
        for f in order:
            cond = lv.transitions[f]
            for parent, W in cond.weights.items():
                W = np.asarray(W, float)
                if parent in at:
                    F[at[f], at[parent]] = W
                else:
                    B.setdefault(parent, np.zeros((d, W.shape[1])))[at[f]] = W
            Q[at[f], at[f]] = np.linalg.inv(_precision_matrix(cond.precision, dims[f]))
            init = lv.initial_states[f]
            P0[at[f], at[f]] = np.linalg.inv(_precision_matrix(init.precision, dims[f]))
            m0[at[f]] = np.broadcast_to(np.asarray(init.offset, float), (dims[f],))
        H, Pi = {}, {}
        for m in modalities:
            cond = lv.likelihoods[m]
            H[m] = np.zeros((lv.modalities[m].dim, d))
            for parent, W in cond.weights.items():
                H[m][:, at[parent]] = np.asarray(W, float)
            Pi[m] = _precision_matrix(cond.precision, lv.modalities[m].dim)
        return cls(tuple(order), F, B, Q, H, Pi, m0, P0)


class KalmanBelief:
    """The exact Kalman filter of a :class:`LinearGaussianLevel` over a fixed set of modalities. Each update keeps
    its prior and posterior moments and the observations; :meth:`readouts` hands them to the JAX level's read-outs."""

    def __init__(self, level: LinearGaussianLevel, modalities: tuple[str, ...]):
        self.level, self.modalities = level, tuple(modalities)
        self.mean, self.cov = None, None
        self.H = np.vstack([level.H[m] for m in self.modalities])
        self.R = _block([np.linalg.inv(level.Pi[m]) for m in self.modalities])
        self.rows = np.cumsum([0] + [level.H[m].shape[0] for m in self.modalities])
        self.history: list[tuple] = []  # (prior mean, prior cov, posterior mean, posterior cov, y) per tick
        self._steady: tuple | None = None  # (prior cov, gain, posterior cov) once the covariance has converged

    def update(self, inputs: dict, y: np.ndarray) -> None:
        """One tick with ``y``, the modalities' values stacked in ``modalities`` order. The covariance recursion does
        not depend on the data: once it has converged its gain is kept (the steady-state filter)."""
        lv, H = self.level, self.H
        if self.mean is None:
            m0, P0 = lv.m0.copy(), lv.P0.copy()
        else:
            m0 = lv.F @ self.mean
            for u, v in inputs.items():
                m0 += lv.B[u] @ v
            P0 = None if self._steady else lv.F @ self.cov @ lv.F.T + lv.Q
        if self._steady:
            P0, K, cov = self._steady
        else:
            HP = H @ P0
            S = HP @ H.T + self.R
            K = np.linalg.solve(S, HP).T
            cov = P0 - K @ S @ K.T
            cov = 0.5 * (cov + cov.T)
            if self.cov is not None and np.max(np.abs(cov - self.cov)) <= 1e-13 * np.max(np.abs(cov)):
                self._steady = (P0, K, cov)
        mean = m0 + K @ (y - H @ m0)
        self.mean, self.cov = mean, cov
        self.history.append((m0, P0, mean, cov, np.array(y, float)))

    def readouts(self, level: GaussianLevel) -> dict[str, np.ndarray]:
        """Per tick, the read-outs of the JAX level ``level`` (:meth:`GaussianLevel.readouts`: free energy, its
        complexity and accuracy, the prediction errors raw and precision-weighted per modality) on this filter's
        priors, posteriors and observations, for the whole run in one ``vmap``."""
        if not self.history:
            return {}
        m0, P0, mu, S, y = (np.array(x) for x in zip(*self.history))
        own = {m: y[:, a:b] for m, a, b in zip(self.modalities, self.rows[:-1], self.rows[1:])}
        reads = jax.jit(jax.vmap(lambda prior, post, obs: level.readouts(prior, post, obs, None, {})))(
            {"mean": m0, "cov": P0}, {"mean": mu, "cov": S}, own)
        out = {key: np.asarray(reads[key], float) for key in ("free_energy", "complexity", "accuracy")}
        for m in self.modalities:
            out[f"accuracy/{m}"] = np.asarray(reads["accuracy_per_modality"][m], float)
            out[f"errors/{m}"] = np.asarray(reads["errors"][m], float)
            out[f"weighted_errors/{m}"] = np.asarray(reads["weighted_errors"][m], float)
        return out


def _block(blocks) -> np.ndarray:
    n = sum(b.shape[0] for b in blocks)
    out = np.zeros((n, n))
    i = 0
    for b in blocks:
        out[i:i + b.shape[0], i:i + b.shape[0]] = b
        i += b.shape[0]
    return out


class StabilityBelief:
    """The stability level's belief update on the host: the modalities from what the level sees, then its Kalman
    filter. ``kinematics`` is the robot's model (a declared load's mass in it); ``params`` tune the leg odometry's
    velocity fusion (those of the walker, :class:`~aihgm.components.locomotion.WalkParams`)."""

    MODALITIES = ("leg_odometry", "imu_acceleration")

    def __init__(self, model: HierarchicalModel, kinematics: RobotKinematics, start_xy, params: WalkParams | None = None):
        self.estimator = make_estimator(kinematics, params or WalkParams())
        self.kalman = KalmanBelief(LinearGaussianLevel.of(model, STABILITY, self.MODALITIES), self.MODALITIES)
        self._level = GaussianLevel(model, model.index(STABILITY), LevelOptions())  # (its read-outs)
        self.start_xy = tuple(start_xy)
        self.state = None
        self._legs = np.zeros(self.kalman.level.B["legs"].shape[1])  # the legs' action as the transition reads it
        self._y = np.zeros(6)

    def imu_sample(self, accelerometer, orientation, dt: float) -> None:
        """A pelvis IMU sample between ticks: the accelerometer drives the leg odometry's velocity (its integral over
        the tick is also the acceleration this level sees)."""
        self.estimator.imu_sample(accelerometer, orientation, dt)

    def update(self, prop, expected_contact: dict | None, zmp_plan):
        """One tick: (first base state, the base state the leg odometry senses). ``prop`` carries the
        ascending joint-state belief in place of the raw encoders; ``zmp_plan`` is the ZMP the legs' policy planned
        last tick."""
        first = None
        if self.state is None:
            first = self.estimator.initialise(prop, self.start_xy)
        st = self.estimator.update(prop, expected_contact)
        if self.estimator.fusion is not None:  # the accelerometer's mean over the tick, as the fusion integrated it
            acceleration = self.estimator.mean_acceleration[:2]
        else:  # the tick's sample
            acceleration = (quat_wxyz_to_matrix(prop.pelvis_orientation) @ np.asarray(prop.pelvis_accelerometer, float)
                            + GRAVITY_VECTOR)[:2]
        y = self._y  # leg_odometry (c, ċ), then imu_acceleration
        y[:2], y[2:4], y[4:] = st.com[:2], st.com_velocity[:2], acceleration
        self._legs[-2:] = zmp_plan
        self.kalman.update({"legs": self._legs}, y)
        self.state = st
        return first, st

    def readouts(self) -> dict[str, np.ndarray]:
        """The run's read-outs per tick, by :mod:`aihgm.messages` (:meth:`KalmanBelief.readouts`)."""
        return self.kalman.readouts(self._level)

    @property
    def com(self) -> np.ndarray:
        """The posterior mean of ``com``: (c_x, c_y, ċ_x, ċ_y)."""
        return self.kalman.mean[:4]
