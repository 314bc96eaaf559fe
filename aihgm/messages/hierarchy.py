r"""The hierarchy scheduler: every level on its own clock, descending priors, ascending evidence, read-outs.

:class:`HierarchicalAgent` inverts a :class:`~aihgm.model.HierarchicalModel` by message passing. Level n ticks
once every :math:`S_n = P_1 \cdots P_n` ticks of the fastest level, at fast ticks :math:`t \equiv 0 \pmod{S_n}` --
the clock of :func:`aihgm.model.sample` (its tick k covers fast ticks :math:`kS_n .. (k+1)S_n - 1`). Each level
is inverted by the scheme its factors call for (:mod:`aihgm.messages.level_categorical`: fpi / vmp / exact and
expected free energy; :mod:`aihgm.messages.level_gaussian`: Kalman or Laplace), chosen per level by
:class:`LevelOptions`.

**One fast tick** (the order of the generative model, :mod:`aihgm.model.hierarchy`: at a shared tick the upper
level goes first and the ascending observation summarises the lower level *after* its update):

1. *top-down*, for every level that ticks, slowest first: empirical prior (initial prior at t = 0, else the
   transition of the last posterior under the last action and the held context); posterior from the level's
   own modalities; action from that posterior (expected free energy, or the policy prior's component / table).
   The **descending message** -- the action, a categorical one as its probability vector (the Bayesian model
   average, Friston, Parr & de Vries 2017), through the link's map -- becomes the context of the level below,
   **held** until the upper level ticks again (the identity transition of the seed).
2. *bottom-up*, fastest first: the **ascending message** into a level that ticks is the declared summary of
   the lower posterior -- the mean of the link's conditional at the lower posterior mean (the predictive
   probabilities for a categorical summary) -- plus the link's noise. Through the link's ``prediction``
   :math:`p(o \mid s^{n+1})`, weighted by its ``gain``, it is evidence for the upper level, whose posterior is
   recomputed from its empirical prior with its own and the ascending evidence. Then the read-outs.

So an upper level acts on its belief *before* this tick's ascending evidence (which arrives after the level
below has used the upper level's message), exactly as the sampler orders them.

**Records** (per level, per fast tick; stacked by :func:`rollout`): ``updated`` (bool: the level ticked),
``prior`` and ``posterior`` (categorical marginals per factor, or ``{"mean", "cov"}`` of the stacked Gaussian
state), ``free_energy`` = ``complexity`` - ``accuracy`` with ``accuracy_per_modality``, ``errors`` and
``weighted_errors`` per modality (Gaussian: precision-weighted; categorical: :math:`o - E_p[o]`, unweighted)
and per continuous factor (the state prediction error), ``action``, ``action_probs`` (categorical actions),
``q_pi`` / ``neg_efe`` (planning levels), ``context`` (held descending message) and ``observations`` (own and
ascending). On fast ticks where a slow level does not update, its record **holds its last values** with
``updated = False``; :func:`on_own_clock` keeps each level's own ticks (the SPM DEM read-outs xn / vn / un are
the precedent for recording these traces).

Everything is pure: ``agent.init(key)`` and ``agent.step(state, observations)`` are jit-able and vmap-able;
:func:`rollout` scans ``step`` over a fast-clock trajectory; :class:`OnlineAgent` wraps a jitted ``step`` for a
simulator loop. The numeric parameters (precisions, tables, gains, noise levels) may be passed as data --
``init(key, params)``, ``step(state, obs, params)``, ``rollout(..., params=...)`` -- so a lesion of them runs
on the same compiled step and a dose sweep is one ``vmap`` (see :class:`HierarchicalAgent`).
The same agent, observations and key give bit-identical records run after run (and the intact
model after a no-op lesion); the online and the scanned forms agree to float32 rounding (XLA compiles a scan body
and a standalone step separately, so the last bits may differ). References: Friston, Rosch, Parr, Price & Bowman (2017), "Deep temporal models and active
inference", Neurosci. Biobehav. Rev. 77:388; Parr & Friston (2018), "The discrete and continuous brain";
Friston et al. (2008), "DEM: a variational treatment of dynamic systems" (the xn/vn/un read-outs).
"""

from __future__ import annotations

import dataclasses
import weakref
from collections.abc import Mapping
from functools import partial
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from aihgm.messages._level_common import FLOAT, LevelOptions, as_probs, conditional_mean, like
from aihgm.messages._tensor import contract, log_stable
from aihgm.messages.level_categorical import CategoricalLevel
from aihgm.messages.level_gaussian import GaussianLevel
from aihgm.model.conditionals import Table, concrete
from aihgm.model.factors import Categorical
from aihgm.model.hierarchy import HierarchicalModel

__all__ = ["HierarchicalAgent", "LevelOptions", "OnlineAgent", "rollout", "on_own_clock"]


def _level_inference(model, i, options):
    lv = model.levels[i]
    if all(isinstance(f, Categorical) for f in lv.states):
        return CategoricalLevel(model, i, options)
    return GaussianLevel(model, i, options)


def _is(x, value) -> bool:
    """``x`` is a concrete scalar equal to ``value`` (a static model's shortcut; a traced parameter never is)."""
    c = concrete(x)
    return c is not None and c.shape == () and float(c) == value


def _message_noise(link, value, t, salt, categorical):
    """Add the link's noise (to the log probabilities of a categorical message), keyed by its seed and the tick.

    Traceable in ``noise`` and ``noise_seed``: the noisy message is selected where ``noise > 0`` (``jnp.where``
    returns the message itself, bit for bit, at noise 0); a static noise of exactly 0 skips the draw."""
    if _is(link.noise, 0.0):
        return value
    k = jax.random.fold_in(jax.random.fold_in(jax.random.PRNGKey(link.noise_seed), t), salt)
    std = jnp.asarray(link.noise, FLOAT)
    eps = std * jax.random.normal(k, value.shape, FLOAT)
    noisy = jax.nn.softmax(log_stable(value) + eps) if categorical else value + eps
    return jnp.where(std > 0.0, noisy, value)


class HierarchicalAgent:
    """Message passing on a hierarchical model: ``init(key) -> state``, ``step(state, obs) -> (state, record)``.

    **Static and data.** The agent's model fixes the *structure* (levels, shapes, periods, parents, components,
    maps, schemes): ``jit`` specialises on it. Its numeric parameters (:meth:`HierarchicalModel.parameters
    <aihgm.model.HierarchicalModel.parameters>`: precisions, tables, preferences, message gains and noise) may be
    passed as *data*: ``init(key, params)``, ``step(state, obs, params)``, ``rollout(agent, obs, key, params=...)``
    -- one compile serves the intact model and every lesion of those numbers (``params=None`` uses the model's own
    values as constants, as before); ``jax.vmap`` over a stacked batch of them sweeps doses (see
    :func:`aihgm.lesions.dose_sweep`). With data parameters every branch on a gain or a noise level is arithmetic:
    a categorical descending message is tempered where ``gain != 1`` (``jnp.where``: bit for bit at 1), a
    continuous one multiplied by its gain, an ascending message's precision multiplied by it (gain 0: no
    evidence), noise selected where ``noise > 0``. Every ascending link with a ``prediction`` enters its level's
    inversion, a cut one (gain 0) with zero weight.

    Args:
        model: the :class:`~aihgm.model.HierarchicalModel` to invert (lesion it first with :mod:`aihgm.lesions`).
        options: per level name, a :class:`LevelOptions` (inference scheme, planner, precisions of action);
            ``default`` for the others.

    ``observations`` for ``step`` are ``{level: {modality: value}}`` for every modality a level generates with its
    own likelihood (categorical: an index or a distribution; continuous: a vector); ascending modalities come
    from the level below. Levels that do not tick at this fast tick ignore theirs. An entry named after one of a
    level's actions is the action actually applied (an efference copy, e.g. from recorded data): it replaces
    the action the level would choose, in its record, its next transition and its descending message.
    """

    def __init__(self, model: HierarchicalModel, options: Mapping[str, LevelOptions] | None = None,
                 default: LevelOptions | None = None):
        options = dict(options or {})
        unknown = set(options) - set(model.level_names)
        if unknown:
            raise KeyError(f"options for unknown levels {sorted(unknown)}; levels: {list(model.level_names)}")
        default = default or LevelOptions()
        delayed = [k.name for k in model.links if float(k.delay) != 0.0]
        if delayed:
            raise ValueError(f"links {delayed} carry a conduction delay, which this scheduler has no clock for; "
                             "run them through aihgm.robot.runner (a delay in seconds on the simulator's clock)")
        self.model = model
        self.options = {n: options.get(n, default) for n in model.level_names}
        self.levels = tuple(_level_inference(model, i, self.options[n]) for i, n in enumerate(model.level_names))
        self.strides = model.strides
        self._jit_step = jax.jit(self.step)

    # -- state -------------------------------------------------------------------------------------------------
    def _dummy_level_state(self, i):
        model, inf = self.model, self.levels[i]
        lv = model.levels[i]
        specs = model.variables(lv.name)
        zeros = lambda s: (jnp.full((s.n,), 1.0 / s.n, FLOAT) if isinstance(s, Categorical)  # noqa: E731
                           else jnp.zeros(s.shape, FLOAT))
        obs = {m: zeros(s) for m, s in lv.modalities.items()}
        ctx = {c: zeros(s) for c, s in model.context_specs[lv.name].items()}
        act_env = {a.name: zeros(a) for a in lv.actions}
        belief = inf.initial_belief()
        return {"belief": belief, "prior": belief, "act_env": act_env, "obs": obs, "context": ctx}

    def init(self, key: jax.Array, params: Mapping[str, Any] | None = None) -> dict:
        """The initial state: tick 0, a key, and per level placeholder beliefs and an empty record."""
        levels = tuple(self._dummy_level_state(i) for i in range(len(self.levels)))
        state = {"t": jnp.zeros((), jnp.int32), "key": key, "levels": levels, "records": None}
        shapes = jax.eval_shape(lambda s, p: self._tick(s, self._dummy_obs(), True, p)[0]["records"], state, params)
        state["records"] = jax.tree.map(lambda s: jnp.zeros(s.shape, s.dtype), shapes)
        return state

    def _dummy_obs(self):
        out = {}
        for lv in self.model.levels:
            out[lv.name] = {m: (jnp.zeros((), jnp.int32) if isinstance(lv.modalities[m], Categorical)
                                else jnp.zeros(lv.modalities[m].shape, FLOAT)) for m in lv.likelihoods}
        return out

    # -- one fast tick -------------------------------------------------------------------------------------------
    def step(self, state: dict, observations: Mapping[str, Mapping[str, Any]],
             params: Mapping[str, Any] | None = None) -> tuple[dict, dict]:
        """One tick of the fastest level; returns the new state and ``{level: record}`` (see module docstring).

        ``params``: numeric parameters as data (a subset of ``model.parameters()``), or ``None`` for the model's."""
        return self._tick(state, observations, None, params)

    def parameters(self, model: HierarchicalModel | None = None) -> dict:
        """``model.parameters()`` (default: this agent's model), after checking that ``model`` -- e.g. a lesion of
        a precision, a gain or a noise level of this agent's model -- has this agent's structure."""
        if model is None or model is self.model:
            return self.model.parameters()
        where = _structure_difference(self.model, model)
        if where is not None:
            raise ValueError(f"the model differs from this agent's in its structure at {where!r}, which is static: "
                             "build a HierarchicalAgent for it")
        return model.parameters()

    def with_parameters(self, params: Mapping[str, Any]) -> "HierarchicalAgent":
        """This agent on ``model.with_parameters(params)`` (values may be tracers); no new jit, no checks."""
        agent = object.__new__(HierarchicalAgent)
        agent.__dict__.update(self.__dict__)
        agent.model = self.model.with_parameters(params)
        agent.levels = tuple(_level_inference(agent.model, i, self.options[n])
                             for i, n in enumerate(agent.model.level_names))
        return agent

    def _tick(self, state, observations, first=None, params=None):
        if params is not None:
            return self.with_parameters(params)._tick(state, observations, first)
        model = self.model
        N = len(self.levels)
        t = state["t"]
        first = (t == 0) if first is None else first
        key_t = jax.random.fold_in(state["key"], t)
        lstates = list(state["levels"])
        ticks = [True if s == 1 else (t % s == 0) for s in self.strides]
        partial_out = [None] * N

        # 1. top-down: prior, posterior from own evidence, action, descending message
        for i in reversed(range(N)):
            inf = self.levels[i]
            lv = model.levels[i]
            own = {m: observations[lv.name][m] for m in lv.likelihoods}
            key_i = jax.random.fold_in(key_t, i)

            def top_down(ls, inf=inf, own=own, key_i=key_i, lv=lv):
                env_prev = dict(ls["obs"])
                env_prev.update(ls["act_env"])
                prior = inf.prior(ls["belief"], env_prev, ls["context"], first)
                post = _posterior(inf, prior, own, None, ls["context"])
                actions, probs, extras = inf.act(post, ls["context"], key_i)
                for a in lv.actions:  # an applied action given with the observations (efference copy) wins
                    if a.name in observations.get(lv.name, {}):
                        given = jnp.asarray(observations[lv.name][a.name])
                        actions[a.name] = given.astype(actions[a.name].dtype)
                        if isinstance(a, Categorical):
                            probs[a.name] = as_probs(given, a.n)
                return prior, post, actions, probs, extras

            shapes = jax.eval_shape(top_down, lstates[i])
            held = jax.tree.map(lambda s: jnp.zeros(s.shape, s.dtype), shapes)
            if state["records"] is not None:
                rec = state["records"][i]
                held = (rec["prior"], rec["posterior"], rec["action"], rec["action_probs"], rec["extras"])
            out = _when(ticks[i], top_down, lstates[i], held)
            partial_out[i] = out
            if i > 0:
                link = model.descending_into(model.levels[i - 1].name)
                if link is not None:
                    ctx = self._descend(link, i, out[2], out[3], t)
                    old = lstates[i - 1]["context"]
                    new = jax.tree.map(lambda n, o: jnp.where(ticks[i], jnp.asarray(n, o.dtype), o), ctx, old)
                    lstates[i - 1] = dict(lstates[i - 1], context=new)

        # 2. bottom-up: ascending messages, final posteriors, read-outs, records
        records = {}
        for i in range(N):
            inf = self.levels[i]
            lv = model.levels[i]
            own = {m: observations[lv.name][m] for m in lv.likelihoods}
            prior, post, actions, probs, extras = partial_out[i]
            asc = {}
            if i > 0:
                below = lstates[i - 1]
                for link in model.ascending_into(lv.name):
                    asc[link.modality] = self._ascend(link, i, below, key_t, t)

            def bottom_up(ls, inf=inf, own=own, asc=asc, prior=prior, post=post, actions=actions, probs=probs, extras=extras, lv=lv):
                if inf.ascending:
                    post = _posterior(inf, prior, own, asc, ls["context"])
                reads = _readouts(inf, prior, post, own, asc if inf.ascending else None, ls["context"])
                obs = {m: _store(lv.modalities[m], v) for m, v in own.items()}
                obs.update({m: _store(lv.modalities[m], v) for m, v in asc.items()})
                new_ls = dict(ls, belief=post, prior=prior, act_env=inf.env_after(actions, probs), obs=obs)
                rec = {"prior": prior, "posterior": post, "action": actions, "action_probs": probs, "extras": extras,
                       "context": ls["context"], "observations": obs}
                rec.update(reads)
                return new_ls, rec

            if state["records"] is None:
                new_ls, rec = bottom_up(lstates[i])
            else:
                old_rec = state["records"][i]
                held_ls = dict(lstates[i])
                new_ls, rec = _when(ticks[i], bottom_up, lstates[i], (held_ls, old_rec))
            lstates[i] = new_ls
            records[lv.name] = rec

        out_records = {n: dict(records[n], updated=jnp.asarray(ticks[i])) for i, n in enumerate(model.level_names)}
        new_state = {"t": t + 1, "key": state["key"], "levels": tuple(lstates),
                     "records": tuple(records[n] for n in model.level_names)}
        return new_state, out_records

    def _descend(self, link, i, actions, probs, t):
        """Context of level i-1 from level i's action: probabilities (identity link) or the map of the values."""
        upper = self.model.levels[i]
        if link.fn is None:
            acts = {a.name: (probs[a.name] if isinstance(a, Categorical) else actions[a.name]) for a in upper.actions}
        else:
            acts = {a.name: actions[a.name] for a in upper.actions}
        ctx = link(acts)
        specs = self.model.context_specs[self.model.levels[i - 1].name]
        out = {}
        for j, (name, spec) in enumerate(specs.items()):
            v = ctx[name]
            if isinstance(spec, Categorical):
                v = as_probs(v, spec.n)
                if not _is(link.gain, 1.0):  # tempered: q^g / Z (uniform at g = 0); exactly q where g == 1
                    g = jnp.asarray(link.gain, FLOAT)
                    v = jnp.where(g == 1.0, v, jax.nn.softmax(g * log_stable(v)))
                v = _message_noise(link, v, t, j, True)
            else:
                v = jnp.asarray(v, FLOAT) if _is(link.gain, 1.0) else jnp.asarray(link.gain, FLOAT) * jnp.asarray(v, FLOAT)
                v = _message_noise(link, v, t, j, False)
            out[name] = v
        return out

    def _ascend(self, link, i, below, key_t, t):
        """The declared summary of the lower posterior (with the link's noise)."""
        lower_inf = self.levels[i - 1]
        cond = link.conditional
        post = below["belief"]
        spec = self.model.levels[i].modalities[link.modality]
        if lower_inf.kind == "gaussian":
            env = lower_inf.split(post["mean"])
        else:
            env = dict(post)
        if isinstance(cond, Table):
            value = contract(jnp.asarray(cond.probs, FLOAT), [env[p] for p in cond.parents], keep=(0,))
        else:
            value = conditional_mean(cond, {p: env[p] for p in cond.parents})
        return _message_noise(link, value, t, 1000 + i, isinstance(spec, Categorical))


def _posterior(inf, prior, own, asc, context):
    if inf.kind == "gaussian":
        return inf.posterior(prior, own, asc, context)
    return inf.posterior(prior, own, asc)


def _readouts(inf, prior, post, own, asc, context):
    if inf.kind == "gaussian":
        return inf.readouts(prior, post, own, asc, context)
    return inf.readouts(prior, post, own, asc)


def _store(spec, value):
    return as_probs(value, spec.n) if isinstance(spec, Categorical) else jnp.asarray(value, FLOAT)


def _when(flag, fn, operand, held):
    """``fn(operand)`` where ``flag`` (a level ticks), else ``held``; a Python ``True`` skips the branch."""
    if isinstance(flag, bool) and flag:
        return fn(operand)
    return jax.lax.cond(flag, lambda x: like(fn(x), held), lambda x: held, operand)


# -- offline and online use ----------------------------------------------------------------------------------------
_AGENTS: "weakref.WeakKeyDictionary[HierarchicalModel, HierarchicalAgent]" = weakref.WeakKeyDictionary()


def _as_agent(model_or_agent, options=None):
    """The agent itself, or one built for a model (cached per model without options, so jit reuses its compile)."""
    if isinstance(model_or_agent, HierarchicalAgent):
        return model_or_agent
    if options is not None:
        return HierarchicalAgent(model_or_agent, options)
    agent = _AGENTS.get(model_or_agent)
    if agent is None:
        agent = _AGENTS[model_or_agent] = HierarchicalAgent(model_or_agent)
    return agent


@partial(jax.jit, static_argnums=0)
def _rollout(agent, key, observations, params=None):
    state = agent.init(key, params)
    return jax.lax.scan(lambda s, o: agent.step(s, o, params), state, observations)


def rollout(model_or_agent, observations: Mapping[str, Mapping[str, jax.Array]], key: jax.Array | None = None,
            options: Mapping[str, LevelOptions] | None = None,
            params: Mapping[str, Any] | HierarchicalModel | None = None) -> tuple[dict, dict]:
    """Run the agent over a trajectory on the fast clock with ``jax.lax.scan``.

    ``observations``: ``{level: {modality: (T, ...)}}`` for every modality with a likelihood (slow levels' own
    observations are also given on the fast clock; only their ticks are read). Returns ``(final_state, records)``
    with every record stacked over the T fast ticks. Jit-compiled per agent; for a batch,
    ``jax.vmap(lambda o, k: rollout(agent, o, k)[1])(observations, keys)``.

    ``params``: the numeric parameters as data -- a dict from ``model.parameters()`` (any subset; values may be
    traced) or a model of the same structure (a lesion of a precision, gain or noise level, checked) -- compiled
    once per agent for all their values: ``rollout(agent, obs, key, params=scale(model, path, 0.1))``; a dose
    sweep is ``jax.vmap(lambda p: rollout(agent, obs, key, params=p)[1])(stack_parameters(models))``.
    """
    agent = _as_agent(model_or_agent, options)
    key = jax.random.PRNGKey(0) if key is None else key
    if isinstance(params, HierarchicalModel):
        params = agent.parameters(params)
    return _rollout(agent, key, observations, params)


_NUMERIC_FIELDS = ("precision", "probs", "gain", "noise", "noise_seed")


def _same(x, y) -> bool:
    if x is y:
        return True
    if type(x) is not type(y):
        return False
    if dataclasses.is_dataclass(x):
        return all(_same(getattr(x, f.name), getattr(y, f.name)) for f in dataclasses.fields(x)
                   if f.name not in _NUMERIC_FIELDS)
    if isinstance(x, Mapping):
        return x.keys() == y.keys() and all(_same(x[k], y[k]) for k in x)
    if isinstance(x, (tuple, list)):
        return len(x) == len(y) and all(_same(a, b) for a, b in zip(x, y))
    if isinstance(x, (np.ndarray, jax.Array, float, int, np.generic)):
        a, b = concrete(x), concrete(y)
        return a is not None and b is not None and a.shape == b.shape and bool(np.array_equal(a, b))
    return x == y


def _structure_difference(a: HierarchicalModel, b: HierarchicalModel) -> str | None:
    """The first path at which two models differ in anything but :meth:`HierarchicalModel.parameters` (or None)."""
    pa, pb = a.parts(), b.parts()
    if pa.keys() != pb.keys():
        return sorted(set(pa) ^ set(pb))[0]
    qa, qb = a.parameters(), b.parameters()
    differ = [path for path in pa if (qa[path].shape != qb[path].shape if path in qa else not _same(pa[path], pb[path]))]
    return max(differ, key=len) if differ else None  # the most specific part (a component, not its policy)


def on_own_clock(records: Mapping[str, Any], model: HierarchicalModel) -> dict:
    """Each level's records at its own ticks only (fast-clock records sliced every S_n ticks)."""
    out = {}
    for lv, s in zip(model.levels, model.strides):
        out[lv.name] = jax.tree.map(lambda x, s=s: x[::s], records[lv.name])
    return out


class OnlineAgent:
    """A stateful wrapper for a simulator loop: ``agent = OnlineAgent(model); record = agent.step(obs)``.

    Holds the state of a :class:`HierarchicalAgent` and calls its jitted ``step``; ``records`` keeps every
    record returned (as host arrays when ``keep=True``). ``params`` (data, see :class:`HierarchicalAgent`): one
    compile of ``step`` serves every value of them.
    """

    def __init__(self, model_or_agent, key: jax.Array | None = None, options=None, keep: bool = False,
                 params: Mapping[str, Any] | HierarchicalModel | None = None):
        self.agent = _as_agent(model_or_agent, options)
        self.keep = keep
        self.params = self.agent.parameters(params) if isinstance(params, HierarchicalModel) else params
        self.reset(jax.random.PRNGKey(0) if key is None else key)

    def reset(self, key: jax.Array) -> None:
        self.state = self.agent.init(key, self.params)
        self.records: list = []

    def step(self, observations) -> dict:
        self.state, record = self.agent._jit_step(self.state, observations, self.params)
        if self.keep:
            self.records.append(jax.device_get(record))
        return record

    def action(self, level: str | None = None) -> dict:
        """The latest actions of ``level`` (default: the fastest level)."""
        name = level or self.agent.model.level_names[0]
        return self.state["records"][self.agent.model.index(name)]["action"]
