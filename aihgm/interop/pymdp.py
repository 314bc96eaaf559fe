"""A drop-in ``Agent`` for code written against ``pymdp.agent.Agent`` (inferactively-pymdp 1.x).

Same constructor arguments, methods and array layouts (leading batch axis on every model array), computed by
:mod:`aihgm.messages` -- pymdp itself is never imported. The agent is an immutable JAX pytree: pass it through
``jax.jit``; :meth:`Agent.infer_parameters` returns a new agent.

Example (one step of active inference)::

    agent = Agent(A, B, C, D, A_dependencies=[[0], [0, 1]], num_controls=[3, 1], policy_len=1)
    qs = agent.infer_states([o0, o1], empirical_prior=agent.D)
    q_pi, neg_efe = agent.infer_policies(qs)
    action = agent.sample_action(q_pi, rng_key=jax.random.split(key, agent.batch_size))
    prior = agent.update_empirical_prior(action, qs)

Differences from pymdp 1.0.4: ``inference_algo="exact"`` also accepts several factors with any dependency lists
(exact Bayes on the joint grid given the factorised empirical prior; :func:`aihgm.messages.categorical.hmm_filter`
carries the full joint over time). ``mmp``, ``ovf``, inductive planning and ``B_action_dependencies`` are not
provided.
"""

from __future__ import annotations

from typing import Any, Sequence

import jax
import jax.numpy as jnp
import numpy as np
from jax import nn, random

from aihgm.messages import action as _action
from aihgm.messages import categorical as _cat
from aihgm.messages import efe as _efe
from aihgm.messages import free_energy as _fe
from aihgm.messages import learning as _learn
from aihgm.messages._tensor import (
    check_indices,
    check_model,
    default_A_dependencies,
    default_B_dependencies,
    num_states_from_B,
)

__all__ = ["Agent", "Policies"]

_ALGOS = ("fpi", "vmp", "exact")


class Policies:
    """The policy table, ``(num_policies, policy_len, num_factors)`` integers, with pymdp's ``Policies`` attributes."""

    def __init__(self, policy_arr):
        arr = np.asarray(policy_arr, dtype=np.int32)
        if arr.ndim != 3:
            raise ValueError(f"policies must have shape (num_policies, policy_len, num_factors); got {arr.shape}")
        self._arr = arr
        self._arr.setflags(write=False)
        self.num_policies, self.horizon = int(arr.shape[0]), int(arr.shape[1])

    @property
    def policy_arr(self) -> jax.Array:
        return jnp.asarray(self._arr)

    def __array__(self, dtype=None, copy=None):
        return self._arr if dtype is None else self._arr.astype(dtype)

    def __getitem__(self, idx):
        return self.policy_arr[idx]

    def __len__(self) -> int:
        return self.num_policies

    @property
    def shape(self):
        return self._arr.shape

    def __hash__(self):
        return hash((self._arr.shape, self._arr.tobytes()))

    def __eq__(self, other):
        return isinstance(other, Policies) and self._arr.shape == other._arr.shape and bool((self._arr == other._arr).all())


def _tuplify(deps):
    return tuple(tuple(int(x) for x in d) for d in deps)


def _batch(x, batch_size: int, event_ndim: int, name: str):
    x = jnp.asarray(x)
    if x.ndim == event_ndim:
        return jnp.broadcast_to(x, (batch_size,) + x.shape)
    if x.ndim == event_ndim + 1:
        if x.shape[0] == batch_size:
            return x
        if x.shape[0] == 1:
            return jnp.broadcast_to(x, (batch_size,) + x.shape[1:])
    raise ValueError(
        f"{name} has shape {x.shape}; its dependency list implies {event_ndim} axes, plus an optional batch axis of "
        f"{batch_size}"
    )


_LEAVES = ("A", "B", "C", "D", "E", "pA", "pB", "gamma", "alpha")
_STATIC = (
    "A_dependencies", "B_dependencies", "num_obs", "num_states", "num_controls", "num_modalities", "num_factors",
    "policies", "control_fac_idx", "policy_len", "inference_algo", "num_iter", "action_selection", "sampling_mode",
    "batch_size", "use_utility", "use_states_info_gain", "use_param_info_gain", "categorical_obs", "learn_A",
    "learn_B", "inference_horizon",
)


@jax.tree_util.register_pytree_node_class
class Agent:
    """Active-inference agent for categorical POMDPs, constructor-compatible with ``pymdp.agent.Agent``."""

    def __init__(
        self,
        A: Sequence,
        B: Sequence,
        C: Sequence | None = None,
        D: Sequence | None = None,
        E: Any | None = None,
        pA: Sequence | None = None,
        pB: Sequence | None = None,
        A_dependencies: Sequence[Sequence[int]] | None = None,
        B_dependencies: Sequence[Sequence[int]] | None = None,
        num_controls: Sequence[int] | None = None,
        control_fac_idx: Sequence[int] | None = None,
        policy_len: int = 1,
        policies: Any | None = None,
        gamma: float = 1.0,
        alpha: float = 1.0,
        use_utility: bool = True,
        use_states_info_gain: bool = True,
        use_param_info_gain: bool = False,
        categorical_obs: bool = False,
        action_selection: str = "deterministic",
        sampling_mode: str = "full",
        inference_algo: str = "fpi",
        inference_horizon: int | None = None,
        num_iter: int = 16,
        batch_size: int = 1,
        learn_A: bool = False,
        learn_B: bool = False,
        **unsupported: Any,
    ) -> None:
        for key, value in unsupported.items():
            if value not in (None, False):
                raise ValueError(f"Agent: option {key}={value!r} of pymdp is not supported by aihgm")
        algo = inference_algo.lower()
        if algo not in _ALGOS:
            raise ValueError(f"inference_algo must be one of {_ALGOS}, not {inference_algo!r}")
        if action_selection not in ("deterministic", "stochastic"):
            raise ValueError(f"action_selection must be 'deterministic' or 'stochastic', not {action_selection!r}")
        if sampling_mode not in ("full", "marginal"):
            raise ValueError(f"sampling_mode must be 'full' or 'marginal', not {sampling_mode!r}")
        if learn_A and pA is None:
            raise ValueError("learn_A=True needs pA (Dirichlet parameters of A)")
        if learn_B and pB is None:
            raise ValueError("learn_B=True needs pB (Dirichlet parameters of B)")
        nm, nf = len(A), len(B)
        A_deps = _tuplify(A_dependencies if A_dependencies is not None else default_A_dependencies(nf, nm))
        B_deps = _tuplify(B_dependencies if B_dependencies is not None else default_B_dependencies(nf))
        if len(A_deps) != nm:
            raise ValueError(f"A_dependencies has {len(A_deps)} entries but A has {nm} modalities")
        if len(B_deps) != nf:
            raise ValueError(f"B_dependencies has {len(B_deps)} entries but B has {nf} factors")
        # Does A / B carry a batch axis? Decide from the number of axes the dependency lists imply.
        A = [jnp.asarray(a) for a in A]
        B = [jnp.asarray(b) for b in B]
        A_batched = [a.ndim == len(A_deps[m]) + 2 for m, a in enumerate(A)]
        B = [_batch(b, batch_size, len(B_deps[f]) + 2, f"B[{f}]") for f, b in enumerate(B)]
        num_states = num_states_from_B(B, B_deps, batch_axes=1)
        A = [_batch(a, batch_size, len(A_deps[m]) + 1, f"A[{m}]") for m, a in enumerate(A)]
        check_model(A, B, A_deps, B_deps, num_states, batch_axes=1)
        num_obs = [int(a.shape[1]) for a in A]
        nc = [int(b.shape[-1]) for b in B]
        if num_controls is not None and list(num_controls) != nc:
            raise ValueError(f"num_controls={list(num_controls)} does not match the last axes of B ({nc})")
        if control_fac_idx is None:
            control_fac_idx = [f for f in range(nf) if nc[f] > 1]
        for f in control_fac_idx:
            if not 0 <= f < nf or nc[f] < 2:
                raise ValueError(f"control_fac_idx names factor {f}, which is not a factor with several controls")
        if policies is None:
            policies = Policies(_efe.construct_policies(nc, policy_len, control_fac_idx))
        elif not isinstance(policies, Policies):
            policies = Policies(np.asarray(policies))
        if policies.shape[2] != nf:
            raise ValueError(f"policies have {policies.shape[2]} factor columns; the model has {nf} factors")

        C = [jnp.zeros((no,)) for no in num_obs] if C is None else list(C)
        if len(C) != nm:
            raise ValueError(f"C has {len(C)} entries; there are {nm} modalities")
        C = [self._batch_C(c, batch_size, policies.horizon, A_batched[m], m) for m, c in enumerate(C)]
        for m, c in enumerate(C):
            if c.shape[-1] != num_obs[m]:
                raise ValueError(f"C[{m}] must end with num_obs[{m}] = {num_obs[m]} entries")
        D = [jnp.ones((n,)) / n for n in num_states] if D is None else list(D)
        if len(D) != nf:
            raise ValueError(f"D has {len(D)} entries; there are {nf} factors")
        D = [_batch(d, batch_size, 1, f"D[{f}]") for f, d in enumerate(D)]
        for f, d in enumerate(D):
            if d.shape[-1] != num_states[f]:
                raise ValueError(f"D[{f}] has {d.shape[-1]} entries; factor {f} has {num_states[f]} states")
        npol = policies.num_policies
        E = jnp.ones((npol,)) / npol if E is None else jnp.asarray(E)
        E = _batch(E, batch_size, 1, "E")
        if E.shape[-1] != npol:
            raise ValueError(f"E has {E.shape[-1]} entries; there are {npol} policies")
        if pA is not None:
            pA = [None if p is None else _batch(p, batch_size, len(A_deps[m]) + 1, f"pA[{m}]") for m, p in enumerate(pA)]
            for m, p in enumerate(pA):
                if p is not None and p.shape != A[m].shape:
                    raise ValueError(f"pA[{m}] has shape {p.shape[1:]}; A[{m}] has {A[m].shape[1:]}")
        if pB is not None:
            pB = [None if p is None else _batch(p, batch_size, len(B_deps[f]) + 2, f"pB[{f}]") for f, p in enumerate(pB)]
            for f, p in enumerate(pB):
                if p is not None and p.shape != B[f].shape:
                    raise ValueError(f"pB[{f}] has shape {p.shape[1:]}; B[{f}] has {B[f].shape[1:]}")
        if use_param_info_gain and pA is None and pB is None:
            raise ValueError("use_param_info_gain=True needs pA or pB")
        if inference_horizon is not None and inference_horizon < 1:
            raise ValueError("inference_horizon must be >= 1")

        self.A, self.B, self.C, self.D, self.E, self.pA, self.pB = A, B, C, D, E, pA, pB
        self.gamma = jnp.broadcast_to(jnp.asarray(gamma, dtype=jnp.float32), (batch_size,))
        self.alpha = jnp.broadcast_to(jnp.asarray(alpha, dtype=jnp.float32), (batch_size,))
        self.A_dependencies, self.B_dependencies = A_deps, B_deps
        self.num_obs, self.num_states, self.num_controls = tuple(num_obs), tuple(num_states), tuple(nc)
        self.num_modalities, self.num_factors = nm, nf
        self.policies = policies
        self.control_fac_idx = tuple(control_fac_idx)
        self.policy_len = int(policies.horizon)
        self.inference_algo = algo
        self.num_iter = int(num_iter)
        self.action_selection = action_selection
        self.sampling_mode = sampling_mode
        self.batch_size = int(batch_size)
        self.use_utility, self.use_states_info_gain = bool(use_utility), bool(use_states_info_gain)
        self.use_param_info_gain = bool(use_param_info_gain)
        self.categorical_obs = bool(categorical_obs)
        self.learn_A, self.learn_B = bool(learn_A), bool(learn_B)
        self.inference_horizon = inference_horizon

    @staticmethod
    def _batch_C(c, batch_size: int, policy_len: int, A_batched: bool, m: int):
        """``C[m]``: ``(num_obs,)`` or time-indexed ``(policy_len, num_obs)``, with an optional batch axis.

        The layout is read from the number of axes and the explicit ``batch_size`` and ``policy_len``: 1 axis is
        ``(num_obs,)``, 3 axes ``(batch | 1, policy_len, num_obs)``. With 2 axes the leading one is a batch axis if its
        length can only be ``batch_size`` (or 1), a time axis if it can only be ``policy_len``; where it could be
        either (e.g. ``policy_len == batch_size``), ``C[m]`` is batched exactly when ``A[m]`` was given batched --
        pymdp's rule, so code written for pymdp reads the same.
        """
        c = jnp.asarray(c)
        layouts = "(num_obs,), (policy_len, num_obs), (batch, num_obs) or (batch, policy_len, num_obs)"
        if c.ndim == 1:
            return jnp.broadcast_to(c, (batch_size,) + c.shape)
        if c.ndim == 2:
            as_batch, as_time = c.shape[0] in (1, batch_size), c.shape[0] == policy_len
            if not (as_batch or as_time):
                raise ValueError(
                    f"C[{m}] has shape {c.shape}; its leading axis is neither the batch ({batch_size}) nor the policy "
                    f"length ({policy_len}); expected {layouts}"
                )
            batched = A_batched if (as_batch and as_time) else as_batch
            if not batched:
                return jnp.broadcast_to(c, (batch_size,) + c.shape)
            return jnp.broadcast_to(c, (batch_size,) + c.shape[1:])
        if c.ndim == 3 and c.shape[0] in (1, batch_size) and c.shape[1] == policy_len:
            return jnp.broadcast_to(c, (batch_size,) + c.shape[1:])
        raise ValueError(f"C[{m}] has shape {c.shape}; expected {layouts} (batch {batch_size}, policy_len {policy_len})")

    # -- pytree -------------------------------------------------------------------------------------------------
    def tree_flatten(self):
        return tuple(getattr(self, k) for k in _LEAVES), tuple(getattr(self, k) for k in _STATIC)

    @classmethod
    def tree_unflatten(cls, aux, children):
        obj = object.__new__(cls)
        for k, v in zip(_LEAVES, children):
            setattr(obj, k, v)
        for k, v in zip(_STATIC, aux):
            setattr(obj, k, v)
        return obj

    def replace(self, **changes) -> "Agent":
        """A copy with some leaves (``A``, ``B``, ``pA``, ...) replaced."""
        leaves, aux = self.tree_flatten()
        new = Agent.tree_unflatten(aux, leaves)
        for k, v in changes.items():
            if k not in _LEAVES:
                raise ValueError(f"replace: {k!r} is not an array attribute of Agent")
            setattr(new, k, v)
        return new

    def get_model_dimensions(self) -> dict:
        return {
            "num_obs": list(self.num_obs), "num_states": list(self.num_states), "num_controls": list(self.num_controls),
            "num_modalities": self.num_modalities, "num_factors": self.num_factors,
            "num_policies": self.policies.num_policies, "policy_len": self.policy_len,
            "inference_horizon": self.inference_horizon,
            "A_dependencies": [list(d) for d in self.A_dependencies], "B_dependencies": [list(d) for d in self.B_dependencies],
        }

    # -- perception ---------------------------------------------------------------------------------------------
    def _obs_distributions(self, observations) -> list[jax.Array]:
        if len(observations) != self.num_modalities:
            raise ValueError(f"{len(observations)} observations given; the model has {self.num_modalities} modalities")
        if self.categorical_obs:
            return [jnp.asarray(o) for o in observations]
        self._check_observations(observations)
        return [nn.one_hot(jnp.asarray(o), self.num_obs[m]) for m, o in enumerate(observations)]

    def _check_observations(self, observations) -> None:
        """Integer observations must lie in ``0..num_obs[m]-1`` (checked when concrete, i.e. outside ``jit``)."""
        for m, o in enumerate(observations):
            check_indices(o, self.num_obs[m], f"observation of modality {m}")

    def infer_states(
        self,
        observations,
        empirical_prior,
        *,
        past_actions=None,
        qs_hist=None,
        valid_steps=None,
        mask=None,
        preprocess_fn=None,
        return_info: bool = False,
    ):
        """Posterior over states; ``fpi``/``exact``: ``qs[f]`` ``(batch, 1, n_f)`` (appended to ``qs_hist``);
        ``vmp``: ``(batch, T, n_f)`` for observations ``(batch, T)`` and ``past_actions`` ``(batch, T-1, F)``."""
        if valid_steps is not None:
            raise ValueError("valid_steps is not supported by aihgm's Agent")
        if not isinstance(empirical_prior, (list, tuple)) or len(empirical_prior) != self.num_factors:
            raise ValueError(f"empirical_prior must be a list with one entry per factor ({self.num_factors})")
        raw_indices = preprocess_fn is None and mask is None and not self.categorical_obs
        o = preprocess_fn(observations) if preprocess_fn is not None else self._obs_distributions(observations)
        A = list(self.A)
        if mask is not None:
            o = list(o)
            for m, mk in enumerate(mask):
                o[m] = mk * o[m] + (1 - mk) / self.num_obs[m]
                A[m] = mk * A[m] + (1 - mk) / self.num_obs[m]
        prior = list(empirical_prior)
        Ad, Bd = self.A_dependencies, self.B_dependencies

        if self.inference_algo in ("fpi", "exact"):
            o_t = [x[:, -1] if x.ndim == 3 else x for x in o]
            if raw_indices:  # integer observations: the likelihood is one slice of A
                self._check_observations(observations)
                o_t = [jnp.asarray(x).astype(jnp.int32) for x in observations]
                o_t = [x[:, -1] if x.ndim == 2 else x for x in o_t]
            if self.inference_algo == "fpi":
                fn = lambda a, ob, p: _cat.fpi(a, ob, p, Ad, self.num_iter)  # noqa: E731
            else:
                fn = lambda a, ob, p: _cat.exact_posterior(a, ob, p, Ad)[0]  # noqa: E731
            qs = jax.vmap(fn)(A, o_t, prior)
            if return_info:
                info = self._vfe_info(jax.vmap(lambda q, p, a, ob: _fe.categorical_free_energy(q, p, a, ob, Ad))(qs, prior, A, o_t))
            qs = [q[:, None] for q in qs]
            if qs_hist is not None:
                qs = [jnp.concatenate([h, q], axis=1) for h, q in zip(qs_hist, qs)]
                if self.inference_horizon is not None:
                    qs = [q[:, -self.inference_horizon:] for q in qs]
            return (qs, info) if return_info else qs

        # vmp over the window
        o = [x if x.ndim == 3 else x[:, None] for x in o]
        if self.inference_horizon is not None:
            o = [x[:, -self.inference_horizon:] for x in o]
            if past_actions is not None:
                past_actions = jnp.asarray(past_actions)[:, -(self.inference_horizon - 1):] if self.inference_horizon > 1 \
                    else jnp.asarray(past_actions)[:, :0]
        T = o[0].shape[1]
        if past_actions is None:
            if T > 1 and any(c > 1 for c in self.num_controls):
                raise ValueError("vmp over more than one step needs past_actions when a factor has several controls")
            past_actions = jnp.zeros((self.batch_size, T - 1, self.num_factors), dtype=jnp.int32)
        past_actions = jnp.asarray(past_actions)
        if past_actions.ndim == 2:
            past_actions = past_actions[..., None] if self.num_factors == 1 else past_actions[:, None]
        if past_actions.shape[1:] != (T - 1, self.num_factors):
            raise ValueError(f"past_actions must have shape (batch, {T - 1}, {self.num_factors}); got {past_actions.shape}")

        def one(a, b, ob, p, u):
            B_seq = _cat.condition_on_actions(b, u)
            q = _cat.vmp(a, B_seq, ob, p, Ad, Bd, self.num_iter)
            return q, _fe.sequence_free_energy(q, p, a, B_seq, ob, Ad, Bd)

        qs, vfe_t = jax.vmap(one)(A, self.B, o, prior, past_actions)
        if return_info:
            return qs, {"vfe_t": vfe_t, "vfe": vfe_t.sum(-1), "vfe_components": {}}
        return qs

    @staticmethod
    def _vfe_info(res: _fe.CategoricalFreeEnergy) -> dict:
        return {
            "vfe_t": res.free_energy,
            "vfe": res.free_energy,
            "vfe_components": {"complexity": res.complexity, "accuracy": res.accuracy,
                               "accuracy_per_modality": res.accuracy_per_modality},
        }

    def update_empirical_prior(self, action, qs):
        """Prior for the next step: the mean-field prediction through ``B`` (``vmp``: the initial prior ``D``)."""
        if self.inference_algo == "vmp":
            return self.D
        action = jnp.asarray(action)
        last = [q[:, -1] for q in qs]
        return jax.vmap(lambda q, b, u: _cat.predict_states(q, b, u, self.B_dependencies))(last, self.B, action)

    # -- planning and action ------------------------------------------------------------------------------------
    def infer_policies(self, qs):
        """``(q_pi, neg_efe)``, each ``(batch, num_policies)``, from the latest beliefs ``qs[f][:, -1]``."""
        last = [q[:, -1] for q in qs]
        pols = self.policies.policy_arr
        flags = dict(use_utility=self.use_utility, use_states_info_gain=self.use_states_info_gain,
                     use_param_info_gain=self.use_param_info_gain)

        def one(q, A, B, C, E, gamma, pA, pB):
            return _efe.infer_policies(q, A, B, C, pols, self.A_dependencies, self.B_dependencies, E, gamma,
                                       pA, pB, **flags)

        pA = self.pA if self.use_param_info_gain else None
        pB = self.pB if self.use_param_info_gain else None
        return jax.vmap(one)(last, self.A, self.B, self.C, self.E, self.gamma, pA, pB)

    def sample_action(self, q_pi, rng_key=None):
        """Action per batch element and factor, ``(batch, num_factors)``; ``rng_key``: one key per batch element
        (or one key, split here) for stochastic selection."""
        if self.action_selection == "stochastic":
            if rng_key is None:
                raise ValueError("Please provide a random number generator key to sample actions stochastically")
            keys = jnp.asarray(rng_key) if not jax.dtypes.issubdtype(jnp.asarray(rng_key).dtype, jax.dtypes.prng_key) else rng_key
            single = keys.ndim == (0 if jax.dtypes.issubdtype(keys.dtype, jax.dtypes.prng_key) else 1)
            if single:
                keys = random.split(keys, self.batch_size)
        else:
            keys = jnp.zeros((self.batch_size, 2), dtype=jnp.uint32)
        pols = self.policies.policy_arr
        if self.sampling_mode == "full":
            fn = lambda q, a, k: _action.sample_policy(q, pols, self.action_selection, a, k)  # noqa: E731
        else:
            fn = lambda q, a, k: _action.sample_action(q, pols, self.num_controls, self.action_selection, a, k)  # noqa: E731
        return jax.vmap(fn)(q_pi, self.alpha, keys)

    # -- learning -----------------------------------------------------------------------------------------------
    def infer_parameters(self, beliefs_A, observations, actions, beliefs_B=None, lr_pA=1.0, lr_pB=1.0, **kwargs):
        """Dirichlet updates of ``pA``/``A`` (``learn_A``) and ``pB``/``B`` (``learn_B``); returns a new agent.

        ``beliefs_A[f]``: ``(batch, T, n_f)``; ``observations[m]``: ``(batch, T)`` (or ``(batch, T, num_obs)`` with
        ``categorical_obs``); ``actions``: ``(batch, T-1, F)`` (``(batch, T, F)`` is accepted as in pymdp, the last
        action ignored). With ``learn_B`` and ``T > 1``, missing or mis-shaped actions raise a ``ValueError``.
        """
        agent = self
        seq = beliefs_A if beliefs_B is None else beliefs_B
        if self.learn_A:
            if not self.categorical_obs:
                self._check_observations(observations)
            obs = [jnp.asarray(o) for o in observations]
            obs = [o[:, None] if (o.ndim == 1 or (self.categorical_obs and o.ndim == 2)) else o for o in obs]
            lr = jnp.broadcast_to(jnp.asarray(lr_pA, dtype=jnp.float32), (self.batch_size,))
            qA, EA = jax.vmap(lambda p, o, q, r: _learn.update_A(p, o, q, self.A_dependencies, r))(
                self.pA, obs, list(beliefs_A), lr)
            A = [a if e is None else e for a, e in zip(self.A, EA)]
            agent = agent.replace(A=A, pA=[p if p is None else p for p in qA])
        T = int(seq[0].shape[1])
        if self.learn_B and T > 1:  # one belief has no transition to learn from
            if actions is None:
                raise ValueError(
                    f"infer_parameters: learn_B=True needs actions of shape (batch, {T - 1}, {self.num_factors}) for a "
                    f"belief sequence of {T} steps; got actions=None"
                )
            acts = jnp.asarray(actions)
            if acts.ndim == 2:
                acts = acts[:, None]
            if acts.ndim != 3 or acts.shape[0] != self.batch_size or acts.shape[2] != self.num_factors \
                    or acts.shape[1] not in (T - 1, T):
                raise ValueError(
                    f"infer_parameters: learn_B=True needs actions of shape (batch, {T - 1}, {self.num_factors}) (or "
                    f"(batch, {T}, {self.num_factors}) with the action after the last belief, as pymdp accepts) for "
                    f"a belief sequence of {T} steps; got shape {tuple(acts.shape)}"
                )
            acts = acts[:, : T - 1]
            lr = jnp.broadcast_to(jnp.asarray(lr_pB, dtype=jnp.float32), (self.batch_size,))
            qB, EB = jax.vmap(lambda p, q, u, r: _learn.update_B(p, q, u, self.B_dependencies, r))(
                self.pB, list(seq), acts, lr)
            B = [b if e is None else e for b, e in zip(self.B, EB)]
            agent = agent.replace(B=B, pB=qB)
        return agent

    # -- convenience ----------------------------------------------------------------------------------------------
    def step(self, observations, empirical_prior, rng_key=None):
        """One perception-action cycle: ``(qs, q_pi, neg_efe, action, next_prior)``. Jit it as a whole."""
        qs = self.infer_states(observations, empirical_prior)
        q_pi, neg_efe = self.infer_policies(qs)
        act = self.sample_action(q_pi, rng_key)
        return qs, q_pi, neg_efe, act, self.update_empirical_prior(act, qs)
