r"""Task 1's planning level as a fast simulator: its own generative model, sampled, batched over environments.

The seed paper trains its planner in "a faster abstraction of the lower levels"; here that abstraction is the
planning level of :mod:`aihgm.robot.box_door_plan` itself. A true state :math:`s = (\text{place}, \text{box},
\text{door}, \text{arms})` (factor indices) evolves by sampling every factor from its ``B`` column given the previous
state and the sub-goal :math:`u`,

.. math:: s^f_{k+1} \sim B_f(\cdot \mid s^f_k, s^{\mathrm{dep}(f)}_k, u_k),

(dependencies: place ← place, door; box ← box, place; door ← door, place, box; arms ← arms), and every modality
is sampled from its likelihood, :math:`o^m_k \sim A_m(\cdot \mid s_k)`.

**Reward** per high-level step, from the true state reached (seed Table S2, top):

.. math:: r = 0.1\,[\text{arms} = \text{nominal}] + [\text{box} = \text{in hands}] + 2\,[\text{box} = \text{on table 2}]
          + 2\,[\text{door} = \text{open}] + 5\,[\text{place} = \text{goal}].

The seed's "passed the table" term has no counterpart: the level has no state for it.

**Spawns** (the seed's training distribution, as ``aihgm run box-door --spawn``): at the start (57 %: elsewhere,
the box on table 1), at table 1 (14 %: the box in front) or at the door (29 %: the box already on table 2 with
probability 0.5, else still on table 1); the door is closed and the arms nominal at every spawn.

:func:`noiseless` gives what a state shows without confusions (A's most likely outcome), which the learner
bootstraps from (:mod:`aihgm.planners.dqn`).

All randomness comes from an explicit :class:`numpy.random.Generator`, so a run is reproducible from its seed.
"""

from __future__ import annotations

import hashlib
from functools import lru_cache
from typing import Callable, Mapping, Sequence

import numpy as np

from aihgm.robot import box_door_plan as plan

FACTORS = ("place", "box", "door", "arms")
SIZES = (len(plan.PLACES), len(plan.BOX), len(plan.DOOR), len(plan.ARM_MODES))
DEPENDENCIES = {"place": ("place", "door"), "box": ("box", "place"), "door": ("door", "place", "box"),
                "arms": ("arms",)}
N_ACTIONS = len(plan.SUBGOALS)
N_OBS = sum(len(labels) for labels in plan.MODALITIES.values())
STEPS = 30  # high-level steps per episode (the seed's)
SPAWNS = {"start": 0.57, "table1": 0.14, "door": 0.29}
REWARD = {"arms_nominal": 0.1, "box_in_hands": 1.0, "box_on_table2": 2.0, "door_open": 2.0, "at_goal": 5.0}

_PLACE, _BOX, _DOOR, _ARMS = range(4)
_P = {name: k for k, name in enumerate(plan.PLACES)}
_B = {name: k for k, name in enumerate(plan.BOX)}


@lru_cache(maxsize=1)
def _model() -> tuple[dict, dict]:
    """The level's tensors: factor -> (B, dependency columns); modality -> (A, dependency columns)."""
    B = {"place": plan._place_transition(), "box": plan._box_transition(), "door": plan._door_transition(),
         "arms": plan._arms_transition()}
    transitions = {f: (B[f], tuple(FACTORS.index(d) for d in DEPENDENCIES[f])) for f in FACTORS}
    likelihoods = {m: (A, tuple(FACTORS.index(d) for d in deps)) for m, (A, deps) in plan.likelihoods().items()}
    return transitions, likelihoods


def fingerprint() -> str:
    """A short hash of the task (the level's tensors, the reward, the spawns, the episode length): a network
    trained in another task is stale."""
    transitions, likelihoods = _model()
    h = hashlib.sha256(repr((sorted(REWARD.items()), sorted(SPAWNS.items()), STEPS)).encode())
    for tensor, _ in (*transitions.values(), *likelihoods.values()):
        h.update(np.ascontiguousarray(tensor, np.float64).tobytes())
    return h.hexdigest()[:16]


def _sample(rng: np.random.Generator, p: np.ndarray) -> np.ndarray:
    """One index per row of ``p`` (n, k), by inverting the cumulative distribution."""
    c = np.cumsum(p, axis=1)
    u = rng.random(len(p)) * c[:, -1]
    return np.minimum((c <= u[:, None]).sum(axis=1), p.shape[1] - 1)


def spawn(rng: np.random.Generator, n: int, where: str | None = None) -> np.ndarray:
    """``n`` initial true states (n, 4), each drawn from :data:`SPAWNS` (or all at ``where``)."""
    if where is not None and where not in SPAWNS:
        raise ValueError(f"unknown spawn {where!r}; known: {', '.join(SPAWNS)}")
    kinds = (rng.choice(len(SPAWNS), size=n, p=list(SPAWNS.values())) if where is None
             else np.full(n, list(SPAWNS).index(where)))
    at_door = kinds == list(SPAWNS).index("door")
    delivered = rng.random(n) < 0.5
    s = np.zeros((n, 4), dtype=np.int64)  # elsewhere, on table 1, closed, nominal
    s[kinds == list(SPAWNS).index("table1"), _PLACE] = _P["table1"]
    s[at_door, _PLACE] = _P["door"]
    s[at_door & delivered, _BOX] = _B["on_table2"]
    return s


def step(rng: np.random.Generator, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """The next true states: every factor sampled from its B column given the previous states and the actions."""
    transitions, _ = _model()
    actions = np.asarray(actions)
    nxt = np.empty_like(states)
    for f, name in enumerate(FACTORS):
        B, deps = transitions[name]
        nxt[:, f] = _sample(rng, B[(slice(None),) + tuple(states[:, d] for d in deps) + (actions,)].T)
    return nxt


def observe(rng: np.random.Generator, states: np.ndarray) -> dict[str, np.ndarray]:
    """Outcomes of every modality, sampled from A: {modality: (n,) indices}."""
    _, likelihoods = _model()
    return {m: _sample(rng, A[(slice(None),) + tuple(states[:, d] for d in deps)].T)
            for m, (A, deps) in likelihoods.items()}


def noiseless(states: np.ndarray) -> dict[str, np.ndarray]:
    """The most likely outcome of every modality (A's argmax): what the states show without confusions."""
    _, likelihoods = _model()
    return {m: A[(slice(None),) + tuple(states[:, d] for d in deps)].argmax(axis=0)
            for m, (A, deps) in likelihoods.items()}


def reward(states: np.ndarray) -> np.ndarray:
    """Seed Table S2's reward of the true states reached (see the module's docstring)."""
    w = REWARD
    return (w["arms_nominal"] * (states[:, _ARMS] == plan.ARM_MODES.index("nominal"))
            + w["box_in_hands"] * (states[:, _BOX] == _B["in_hands"])
            + w["box_on_table2"] * (states[:, _BOX] == _B["on_table2"])
            + w["door_open"] * (states[:, _DOOR] == plan.DOOR.index("open"))
            + w["at_goal"] * (states[:, _PLACE] == _P["goal"]))


def delivered(states: np.ndarray) -> np.ndarray:
    """The task done: the box on table 2 and the robot at the goal."""
    return (states[:, _BOX] == _B["on_table2"]) & (states[:, _PLACE] == _P["goal"])


def encode(obs: Mapping[str, int | np.ndarray]) -> np.ndarray:
    """One-hot outcomes of the modalities, concatenated in :data:`aihgm.robot.box_door_plan.MODALITIES` order:
    (14,) for {modality: index}, (n, 14) for {modality: (n,) indices}. Raises ValueError on an unknown or missing
    modality or an outcome out of range."""
    unknown = set(obs) - set(plan.MODALITIES)
    if unknown:
        raise ValueError(f"unknown modality {sorted(unknown)[0]!r}; known: {', '.join(plan.MODALITIES)}")
    parts = []
    for m, labels in plan.MODALITIES.items():
        if m not in obs:
            raise ValueError(f"missing modality {m!r}")
        idx = np.asarray(obs[m])
        if not np.issubdtype(idx.dtype, np.integer) or np.any((idx < 0) | (idx >= len(labels))):
            raise ValueError(f"modality {m!r}: outcome {obs[m]!r} is not an index in 0..{len(labels) - 1}")
        parts.append(np.eye(len(labels), dtype=np.float32)[idx])
    return np.concatenate(parts, axis=-1)


def evaluate(act: Callable[[np.ndarray], np.ndarray], episodes: int = 100, seed: int | Sequence[int] = 0,
             where: str | None = "start", steps: int = STEPS) -> dict:
    """Run a policy ``act`` (encoded observations (n, 14) -> sub-goals (n,)) for ``episodes`` seeded episodes from
    ``where`` (None: the training spawns).

    Returns the success rate (the box on table 2 and the robot at the goal by the last step), the mean number of
    steps to that among the successes, and the mean undiscounted return."""
    rng = np.random.default_rng(seed)
    s = spawn(rng, episodes, where)
    first = np.full(episodes, -1)
    ret = np.zeros(episodes)
    for k in range(1, steps + 1):
        s = step(rng, s, act(encode(observe(rng, s))))
        ret += reward(s)
        first[(first < 0) & delivered(s)] = k
    done = first > 0
    return {"episodes": episodes, "spawn": where or "training", "success_rate": float(done.mean()),
            "mean_steps": float(first[done].mean()) if done.any() else None, "mean_return": float(ret.mean())}
