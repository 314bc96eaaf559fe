r"""Inverting one continuous level at one tick: Kalman / Laplace updates, read-outs, action.

The level's continuous factors are stacked into one Gaussian state :math:`z` with belief :math:`N(\mu, \Sigma)`.

- **empirical prior** -- at k = 0 the initial prior; afterwards the (extended) Kalman prediction
  :math:`m^- = f(\mu_{k-1}, u_{k-1}, c_k, o_{k-1})`, :math:`P^- = J \Sigma J^\top + \Pi_x^{-1}` with
  :math:`J = \partial f / \partial z` (exact, :func:`aihgm.messages.gaussian.kalman_predict`, for linear-Gaussian
  transitions). A categorical context enters a linear-Gaussian transition as its probability vector:
  :math:`G\,q(c)`, the Bayesian model average of the set points the level above predicts.
- **posterior** -- the modalities the level sees (its likelihoods :math:`y_m = g_m(z) + v_m`) and the ascending
  evidence (a link's ``prediction`` of the lower level's summary, its precision times the link's gain) are
  stacked: :func:`aihgm.messages.gaussian.kalman_update` (linear likelihoods) or
  :func:`aihgm.messages.gaussian.laplace_update` (Gauss-Newton on the Laplace free energy; predictive coding).
- **read-outs** (SPM's DEM xn / vn / un are the precedent) -- the sensory prediction errors
  :math:`\varepsilon_m = y_m - g_m(m^-)` (the innovations) and :math:`\Pi_m \varepsilon_m`, the state prediction
  error :math:`\varepsilon_x = \mu - m^-` and :math:`(P^-)^{-1}\varepsilon_x`, and the free energy
  :math:`F = \mathrm{KL}[q \| N(m^-, P^-)] - \sum_m E_q \ln N(y_m; g_m(z), \Pi_m^{-1})` with the likelihood
  linearised at :math:`\mu`. For a linear-Gaussian level :math:`q` is the exact filtering posterior and
  :math:`F_k = -\ln p(y_k \mid y_{<k})` (Friston et al. 2007, "Variational free energy and the Laplace
  approximation").
- **action** -- the mean of the policy prior: a component's output ``component(mu, context)`` (the reflex),
  or the mean of a Gaussian policy.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from aihgm.messages import gaussian as _gauss
from aihgm.messages._level_common import (
    FLOAT, LevelOptions, as_probs, block_diag, conditional_mean, covariance_matrix, parent_inputs, precision_matrix,
)
from aihgm.model.conditionals import LinearGaussian, Table, concrete
from aihgm.model.errors import ModelSpecificationError
from aihgm.model.factors import Categorical, Continuous

_LOG2PI = float(np.log(2.0 * np.pi))


def _is_one(x) -> bool:
    c = concrete(x)
    return c is not None and c.shape == () and float(c) == 1.0


def _scaled(fn, s):
    return fn if s is None else (lambda z: s * fn(z))


class GaussianLevel:
    """Belief updates of a level whose state factors are all continuous (built once; methods are pure)."""

    kind = "gaussian"

    def __init__(self, model, index: int, options: LevelOptions):
        lv = model.levels[index]
        self.level, self.name, self.options = lv, lv.name, options
        for f in lv.states:
            if not isinstance(f, Continuous):
                raise ModelSpecificationError(
                    f"level '{lv.name}': mixing categorical and continuous factors in one level is not supported; "
                    "split them into two levels")
        self.specs = model.variables(lv.name)
        self.order = [f.name for f in lv.states]
        dims = [f.dim for f in lv.states]
        starts = np.concatenate([[0], np.cumsum(dims)])
        self.slices = {f: slice(int(a), int(b)) for f, a, b in zip(self.order, starts[:-1], starts[1:])}
        self.dim = int(starts[-1])
        for role in ("transitions", "initial_states"):
            for f, cond in getattr(lv, role).items():
                if getattr(cond, "precision", None) is None:
                    raise ModelSpecificationError(f"level '{lv.name}', {role} of '{f}': needs a Gaussian with a precision")
        self.own = list(lv.likelihoods)
        # every link with a prediction is evidence, weighted by its gain (data: a cut one, gain 0, weighs nothing)
        self.ascending = [k for k in model.ascending_into(lv.name) if k.prediction is not None]
        linear = all(isinstance(lv.likelihoods[m], LinearGaussian) for m in self.own) and all(
            isinstance(k.prediction, LinearGaussian) for k in self.ascending)
        self.method = options.inference or ("kalman" if linear else "laplace")
        if self.method not in ("kalman", "laplace"):
            raise ValueError(f"level '{lv.name}': inference must be 'kalman' or 'laplace', not {self.method!r}")
        self.Q = block_diag([covariance_matrix(lv.transitions[f].precision, self.specs[f].dim) for f in self.order])

    # -- helpers ------------------------------------------------------------------------------------------------
    def split(self, z):
        return {f: z[s] for f, s in self.slices.items()}

    def _env(self, z, env):
        out = dict(env)
        out.update(self.split(z))
        return out

    def initial_belief(self):
        return {"mean": jnp.zeros((self.dim,), FLOAT), "cov": jnp.eye(self.dim, dtype=FLOAT)}

    # -- prior ---------------------------------------------------------------------------------------------------
    def prior(self, belief, env_prev, context, first):
        lv = self.level

        def initial():
            means = [conditional_mean(lv.initial_states[f], parent_inputs(lv.initial_states[f], context, self.specs))
                     for f in self.order]
            cov = block_diag([covariance_matrix(lv.initial_states[f].precision, self.specs[f].dim) for f in self.order])
            return {"mean": jnp.concatenate(means).astype(FLOAT), "cov": cov.astype(FLOAT)}

        def predicted():
            base = dict(env_prev)
            base.update(context)

            def f(z):
                env = self._env(z, base)
                return jnp.concatenate([
                    conditional_mean(lv.transitions[g], parent_inputs(lv.transitions[g], env, self.specs))
                    for g in self.order])

            J = jax.jacfwd(f)(belief["mean"])
            mean, cov = _gauss.kalman_predict(belief["mean"], belief["cov"], J, self.Q, f(belief["mean"]) - J @ belief["mean"])
            return {"mean": mean.astype(FLOAT), "cov": cov.astype(FLOAT)}

        if isinstance(first, bool):
            return initial() if first else predicted()
        return jax.lax.cond(first, initial, predicted)

    # -- evidence ------------------------------------------------------------------------------------------------
    def _modalities(self, own_obs, asc_obs, context):
        """(name, g, y, Pi, gain) for every modality that informs the states this tick; ``Pi`` is the declared
        precision, ``gain`` ``None`` for the level's own modalities and the link's gain for ascending evidence,
        whose precision is ``gain * Pi``."""
        out = []
        lv = self.level
        for m in self.own:
            cond = lv.likelihoods[m]
            out.append((m, cond, jnp.asarray(own_obs[m], FLOAT), precision_matrix(cond.precision, self.specs[m].dim), None))
        if asc_obs is not None:
            for link in self.ascending:
                cond = link.prediction
                Pi = precision_matrix(cond.precision, self.specs[link.modality].dim)
                out.append((link.modality, cond, jnp.asarray(asc_obs[link.modality], FLOAT), Pi, link.gain))
        return out

    @staticmethod
    def _weighted(Pi, gain):
        return Pi if gain is None else jnp.asarray(gain, FLOAT) * Pi

    def _g(self, cond, context):
        return lambda z: conditional_mean(cond, parent_inputs(cond, self._env(z, context), self.specs))

    def posterior(self, prior, own_obs, asc_obs=None, context=None):
        mods = self._modalities(own_obs, asc_obs, context or {})
        if not mods:
            return dict(prior)
        m0, P0 = prior["mean"], prior["cov"]
        if self.method == "kalman":
            # evidence of precision gain * Pi as the rows sqrt(gain) (y, g) of precision Pi: the same update, and
            # no information (zero rows, zero innovation) at gain 0, where (gain * Pi)^{-1} does not exist
            scales = [None if gain is None or _is_one(gain) else jnp.sqrt(jnp.asarray(gain, FLOAT))
                      for *_, gain in mods]
            gs = [_scaled(self._g(c, context or {}), s) for (_, c, _, _, _), s in zip(mods, scales)]
            g = lambda z: jnp.concatenate([gi(z) for gi in gs])  # noqa: E731
            y = jnp.concatenate([yi if s is None else s * yi for (_, _, yi, _, _), s in zip(mods, scales)])
            H = jax.jacfwd(g)(m0)
            R = block_diag([jnp.linalg.inv(P) if P.ndim == 2 else P for _, _, _, P, _ in mods])
            mean, cov, _, _ = _gauss.kalman_update(m0, P0, H, R, g(m0) - H @ m0, y)
        else:
            gs = [self._g(c, context or {}) for _, c, _, _, _ in mods]
            g = lambda z: jnp.concatenate([gi(z) for gi in gs])  # noqa: E731
            y = jnp.concatenate([yi for _, _, yi, _, _ in mods])
            Pi = block_diag([self._weighted(P, gain) for *_, P, gain in mods])
            res = _gauss.laplace_update(g, y, m0, jnp.linalg.inv(P0), Pi, num_iter=self.options.num_iter)
            mean, cov = res.mean, jnp.linalg.inv(res.precision)
        return {"mean": mean.astype(FLOAT), "cov": (0.5 * (cov + cov.T)).astype(FLOAT)}

    def readouts(self, prior, post, own_obs, asc_obs, context=None):
        context = context or {}
        m0, P0 = prior["mean"], prior["cov"]
        mu, S = post["mean"], post["cov"]
        d = self.dim
        P0_inv = jnp.linalg.inv(P0)
        diff = mu - m0
        complexity = 0.5 * (jnp.trace(P0_inv @ S) + diff @ P0_inv @ diff - d
                            + jnp.linalg.slogdet(P0)[1] - jnp.linalg.slogdet(S)[1])
        acc, errors, weighted = {}, {}, {}
        for m, cond, y, Pi, gain in self._modalities(own_obs, asc_obs, context):
            Pi = self._weighted(Pi, gain)
            g = self._g(cond, context)
            e_post = y - g(mu)
            H = jax.jacfwd(g)(mu)
            acc[m] = (-0.5 * (e_post @ Pi @ e_post + jnp.trace(Pi @ H @ S @ H.T))
                      + 0.5 * jnp.linalg.slogdet(Pi)[1] - 0.5 * y.shape[0] * _LOG2PI)
            if gain is not None and not _is_one(gain):  # a cut message (gain 0) adds no accuracy (not -inf)
                acc[m] = jnp.where(jnp.asarray(gain, FLOAT) > 0.0, acc[m], 0.0)
            e = y - g(m0)
            errors[m], weighted[m] = e, Pi @ e
        wx = P0_inv @ diff
        for f, s in self.slices.items():
            errors[f], weighted[f] = diff[s], wx[s]
        accuracy = sum(acc.values()) if acc else jnp.zeros((), FLOAT)
        return {
            "free_energy": complexity - accuracy, "complexity": complexity, "accuracy": accuracy,
            "accuracy_per_modality": acc, "errors": errors, "weighted_errors": weighted,
        }

    # -- action --------------------------------------------------------------------------------------------------
    def act(self, post, context, key):
        lv = self.level
        env = self._env(post["mean"], context)
        actions, probs = {}, {}
        for a in lv.actions:
            cond = lv.policies[a.name]
            if isinstance(a, Categorical):
                if not isinstance(cond, Table):
                    raise ModelSpecificationError(f"level '{lv.name}', action '{a.name}': needs a table policy")
                p = jnp.asarray(cond.probs, FLOAT)
                for par in cond.parents:
                    p = jnp.tensordot(p, env[par], axes=([1], [0]))
                actions[a.name], probs[a.name] = jnp.argmax(p).astype(jnp.int32), p
            else:
                actions[a.name] = conditional_mean(cond, parent_inputs(cond, env, self.specs)).reshape(a.shape)
        return actions, probs, {}

    def env_after(self, actions, probs):
        return {a: (as_probs(v, self.level.action_factors[a].n) if isinstance(self.level.action_factors[a], Categorical)
                    else jnp.asarray(v, FLOAT)) for a, v in actions.items()}
