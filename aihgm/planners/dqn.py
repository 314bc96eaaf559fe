r"""The seed paper's planner: a Double DQN over the planning level's sub-goals, trained in the abstract task.

**Network** (the seed's released code): an MLP :math:`Q_\theta(o, \cdot)` from the one-hot observation (14 numbers,
:func:`aihgm.planners.abstract_task.encode`) through two ReLU layers of 64 to the 12 sub-goals; weights and biases
drawn as PyTorch's ``nn.Linear`` does, :math:`U(-1/\sqrt{n_\mathrm{in}}, 1/\sqrt{n_\mathrm{in}})`.

**Double DQN** (van Hasselt, Guez & Silver 2016, "Deep reinforcement learning with double Q-learning"): the online
network chooses the next action and the target network :math:`\bar\theta` values it,

.. math:: y = \kappa r + \gamma\, Q_{\bar\theta}\big(\bar o', \arg\max_a Q_\theta(\bar o', a)\big)\,(1 - \mathrm{done}),
          \qquad L(\theta) = \mathbb{E}_{(o, a, r, \bar o') \sim \mathcal{D}}\,
          \mathrm{Huber}_1\big(Q_\theta(o, a) - y\big),

with Adam (lr 1e-3), :math:`\gamma = 0.99`, minibatches of 128 from a replay buffer of :math:`10^5` transitions,
one update per transition collected, a Polyak-averaged target :math:`\bar\theta \leftarrow (1 - \tau)\bar\theta +
\tau\theta` after every update (:math:`\tau = 0.005`; Lillicrap et al. 2016), :math:`\epsilon`-greedy exploration
with :math:`\epsilon` linear from 1 to 0.02 over the first 500 episodes, 2000 episodes of 30 high-level steps (run
as rounds of 64 parallel environments). Four changes to the seed's recipe; with all four, 10 of the seeds 0-10
deliver the box in 79-93 % of 100 greedy episodes from the start (the optimum of the fully observed level: 91 %);
without the reward's scale, or without the noiseless bootstrap, none of the seeds 0-5 does; without the selection,
the last network of 3 of the seeds 0-9 delivers in at most 53 %:

- **no terminal at the time limit**: the 30-step limit truncates an episode, so the target bootstraps through it
  (done = 0; Pardo et al. 2018, "Time limits in reinforcement learning"): the observation carries no clock;
- **the reward scaled** by :math:`\kappa = 0.01` inside the learner, so that values are :math:`O(1)`
  (:math:`\le 9.1`) for Adam's bounded steps and the Huber threshold of 1 (cf. the reward clipping of Mnih et al.
  2015; at the seed's scale, values near 900, the Huber loss is a median regression and the values lag far behind);
  the saved network's output layer is divided by :math:`\kappa`, so :class:`DQNPolicy` returns Q in reward units;
- **bootstrapping from the noiseless outcome** :math:`\bar o'` of the next true state (A's most likely outcome; the
  simulator knows the state) while the input :math:`o` stays the sampled, confusable outcome: with 2 % confusions on
  each of five modalities an observation is not Markov, and bootstrapping through a confused one at
  :math:`\gamma = 0.99` drags every value towards the common states' (a 1 % leak a step into a state worth 700
  lowers a value of 910 to about 805); :math:`Q(o, a)` is then :math:`E[\kappa r + \gamma V(\bar o') \mid o, a]`;
- **model selection**: from the round where :math:`\epsilon` reaches 0.02 on, the greedy policy of the averaged
  network :math:`\bar\theta` is scored by its mean return on 256 fixed episodes from the training spawns; the best
  is the one saved (the greedy policy of a DQN swings between rounds where sub-goals nearly tie).

:func:`train` checkpoints every ``checkpoint_every`` episodes (parameters, target, optimizer state, replay buffer,
random state, episode counter, learning curve, the selection so far), so ``resume=True`` continues exactly as an
uninterrupted run. :class:`DQNPolicy` serves the trained network to the level: its greedy sub-goal or the softmax
policy prior :math:`p(u \mid o) \propto \exp(Q(o, u) / T)`.
"""

from __future__ import annotations

import csv
import dataclasses
import os
import pickle
import sys
import time
from functools import lru_cache
from pathlib import Path
from typing import Mapping

import jax
import jax.numpy as jnp
import numpy as np
import optax
from tqdm import tqdm

from aihgm.planners import abstract_task as task

DEFAULT_WEIGHTS = Path(__file__).resolve().parents[2] / "models" / "planner" / "box_door_dqn.npz"
CHECKPOINT = "checkpoint.pkl"
WINDOW = 50  # episodes in the learning curve's moving average


@dataclasses.dataclass(frozen=True)
class Config:
    """Hyper-parameters: the seed's, the batching of environments, the target's update rate, the reward's scale
    and the model selection (see the module's docstring)."""

    seed: int = 0
    hidden: tuple[int, ...] = (64, 64)
    lr: float = 1e-3
    gamma: float = 0.99
    batch: int = 128
    buffer: int = 100_000
    eps_start: float = 1.0
    eps_end: float = 0.02
    eps_episodes: int = 500
    tau: float = 0.005  # Polyak rate of the target network, per update
    huber: float | None = 1.0  # Huber loss threshold (scaled units); None: squared error
    reward_scale: float = 0.01  # kappa: the learner's rewards and values, in units of 1 / kappa
    n_envs: int = 64  # environments run in parallel (one episode each per round)
    learn_start: int = 128  # transitions in the buffer before the first update
    replay_ratio: int = 1  # updates per transition collected
    checkpoint_every: int = 100  # episodes
    select_episodes: int = 256  # evaluation episodes of the model selection


# -- the network --------------------------------------------------------------------------------------------------

def init_params(key: jax.Array, sizes: tuple[int, ...]) -> list[dict[str, jax.Array]]:
    """An MLP's layers [{w: (n_in, n_out), b: (n_out,)}], PyTorch's default uniform initialisation."""
    params = []
    for n_in, n_out, k in zip(sizes[:-1], sizes[1:], jax.random.split(key, len(sizes) - 1)):
        kw, kb = jax.random.split(k)
        bound = 1.0 / np.sqrt(n_in)
        params.append({"w": jax.random.uniform(kw, (n_in, n_out), minval=-bound, maxval=bound),
                       "b": jax.random.uniform(kb, (n_out,), minval=-bound, maxval=bound)})
    return params


def q_values(params: list[dict[str, jax.Array]], x: jax.Array) -> jax.Array:
    """Q(o, ·) of encoded observations x (..., n_in): ReLU hidden layers, a linear output."""
    for layer in params[:-1]:
        x = jax.nn.relu(x @ layer["w"] + layer["b"])
    return x @ params[-1]["w"] + params[-1]["b"]


_q_jit = jax.jit(q_values)


# -- Double DQN ---------------------------------------------------------------------------------------------------

def td_loss(params, target, batch: Mapping[str, jax.Array], gamma: float, huber: float | None) -> jax.Array:
    """Mean Double DQN loss of a minibatch {obs, action, reward, next_obs, done} (see the module's docstring;
    ``next_obs`` is what the target is computed from)."""
    q = jnp.take_along_axis(q_values(params, batch["obs"]), batch["action"][:, None], axis=1)[:, 0]
    a_star = jnp.argmax(q_values(params, batch["next_obs"]), axis=1)
    q_next = jnp.take_along_axis(q_values(target, batch["next_obs"]), a_star[:, None], axis=1)[:, 0]
    y = jax.lax.stop_gradient(batch["reward"] + gamma * (1.0 - batch["done"]) * q_next)
    return jnp.mean(optax.huber_loss(q, y, delta=huber) if huber else 0.5 * (q - y) ** 2)


@lru_cache(maxsize=8)
def make_update(lr: float, gamma: float, tau: float, huber: float | None):
    """(optimizer, update): ``update(params, target, opt_state, batches)`` applies one Adam step per minibatch of
    ``batches`` (a leading axis of minibatches, scanned), each followed by the target's Polyak step; it returns
    (params, target, opt_state, losses before each step). Jitted; the parameters are pytree arguments."""
    optimizer = optax.adam(lr)

    def one(carry, batch):
        params, target, opt_state = carry
        loss, grads = jax.value_and_grad(td_loss)(params, target, batch, gamma, huber)
        updates, opt_state = optimizer.update(grads, opt_state, params)
        params = optax.apply_updates(params, updates)
        return (params, optax.incremental_update(params, target, tau), opt_state), loss

    @jax.jit
    def update(params, target, opt_state, batches):
        (params, target, opt_state), losses = jax.lax.scan(one, (params, target, opt_state), batches)
        return params, target, opt_state, losses

    return optimizer, update


def epsilon(episode: np.ndarray | int, cfg: Config) -> np.ndarray:
    """Exploration rate of an episode index: linear from eps_start to eps_end over the first eps_episodes."""
    frac = np.minimum(np.asarray(episode, float) / cfg.eps_episodes, 1.0)
    return cfg.eps_start + frac * (cfg.eps_end - cfg.eps_start)


class ReplayBuffer:
    """A numpy ring buffer of transitions {obs, action, reward, next_obs (what the target is computed from), done},
    observations stored as their one-hot bytes."""

    def __init__(self, capacity: int, n_obs: int):
        self.capacity, self.size, self.head = capacity, 0, 0
        self.data = {"obs": np.zeros((capacity, n_obs), np.uint8), "action": np.zeros(capacity, np.int32),
                     "reward": np.zeros(capacity, np.float32), "next_obs": np.zeros((capacity, n_obs), np.uint8),
                     "done": np.zeros(capacity, np.float32)}

    def add(self, **batch: np.ndarray) -> None:
        """Append n transitions (arrays with a leading axis n), overwriting the oldest when full."""
        n = len(batch["action"])
        idx = (self.head + np.arange(n)) % self.capacity
        for name, value in batch.items():
            self.data[name][idx] = value
        self.head, self.size = (self.head + n) % self.capacity, min(self.size + n, self.capacity)

    def sample(self, rng: np.random.Generator, k: int, batch: int) -> dict[str, np.ndarray]:
        """k minibatches of ``batch`` transitions drawn uniformly: arrays with leading axes (k, batch)."""
        idx = rng.integers(0, self.size, size=(k, batch))
        out = {name: value[idx] for name, value in self.data.items()}
        out["obs"], out["next_obs"] = out["obs"].astype(np.float32), out["next_obs"].astype(np.float32)
        return out

    def state(self) -> dict:
        return {"size": self.size, "head": self.head, "data": {k: v[:self.size] for k, v in self.data.items()}}

    def restore(self, state: dict) -> None:
        self.size, self.head = state["size"], state["head"]
        for name, value in state["data"].items():
            self.data[name][:self.size] = value


# -- weights and the policy ---------------------------------------------------------------------------------------

def save_weights(path: str | os.PathLike, params, fingerprint: str = "") -> None:
    """The network alone, as a small .npz (w0, b0, w1, b1, ...), with the fingerprint of the abstract task it was
    trained in (:func:`aihgm.planners.abstract_task.fingerprint`)."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    layers = {f"{k}{i}": np.asarray(layer[k], np.float32) for i, layer in enumerate(params) for k in ("w", "b")}
    np.savez(path, fingerprint=np.array(fingerprint), **layers)


def load_weights(path: str | os.PathLike) -> list[dict[str, jax.Array]]:
    """The layers saved by :func:`save_weights`."""
    with np.load(path) as f:
        n = sum(name.startswith("w") for name in f.files)
        return [{"w": jnp.asarray(f[f"w{i}"]), "b": jnp.asarray(f[f"b{i}"])} for i in range(n)]


class DQNPolicy:
    """The trained planner for the box-door planning level; observations are {modality: outcome index}.
    ``fingerprint``: that of the abstract task it was trained in (stale if not today's)."""

    def __init__(self, weights_path: str | os.PathLike = DEFAULT_WEIGHTS):
        self.params = load_weights(weights_path)
        with np.load(weights_path) as f:
            self.fingerprint = str(f["fingerprint"]) if "fingerprint" in f.files else ""
        shape = (self.params[0]["w"].shape[0], self.params[-1]["w"].shape[1])
        if shape != (task.N_OBS, task.N_ACTIONS):
            raise ValueError(f"{weights_path}: a network {shape[0]} -> {shape[1]}, "
                             f"not {task.N_OBS} -> {task.N_ACTIONS}")

    def q(self, obs: Mapping[str, int]) -> np.ndarray:
        """Q(o, ·), one value per sub-goal (12,)."""
        x = task.encode(obs)
        if x.ndim != 1:
            raise ValueError("DQNPolicy takes one observation {modality: outcome index}")
        return np.asarray(_q_jit(self.params, x))

    def act(self, obs: Mapping[str, int]) -> int:
        """The greedy sub-goal argmax_u Q(o, u)."""
        return int(np.argmax(self.q(obs)))

    def probs(self, obs: Mapping[str, int], temperature: float = 1.0) -> np.ndarray:
        """The policy prior softmax(Q(o, ·) / temperature)."""
        if not temperature > 0:
            raise ValueError(f"temperature must be positive, got {temperature!r}")
        z = self.q(obs) / temperature
        p = np.exp(z - z.max())
        return p / p.sum()


def _rescaled(params, factor: float):
    """The same network with its output layer times ``factor``."""
    last = {k: v * factor for k, v in params[-1].items()}
    return [*params[:-1], last]


def greedy(params):
    """Encoded observations (n, 14) -> greedy sub-goals (n,), for :func:`aihgm.planners.abstract_task.evaluate`."""
    return lambda x: np.asarray(jnp.argmax(_q_jit(params, x), axis=1))


# -- training -----------------------------------------------------------------------------------------------------

def _to_numpy(tree):
    return jax.tree.map(np.asarray, tree)


def _save_checkpoint(path: Path, state: dict) -> None:
    tmp = path.with_suffix(".tmp")
    with open(tmp, "wb") as f:
        pickle.dump(state, f, protocol=pickle.HIGHEST_PROTOCOL)
    os.replace(tmp, path)  # atomic: an interrupted write leaves the previous checkpoint


def _log(out: Path, line: str) -> None:
    with open(out / "train.log", "a") as f:
        f.write(line + "\n")


def _write_curve(out: Path, rows: list[tuple], selected: int) -> float:
    """learning_curve.csv and .png (the saved network's episode marked); returns the last moving average of the
    return."""
    returns = np.array([r[1] for r in rows])
    ma = np.array([returns[max(0, i + 1 - WINDOW):i + 1].mean() for i in range(len(returns))])
    with open(out / "learning_curve.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["episode", "return", f"return_ma{WINDOW}", "epsilon", "success"])
        for (e, ret, eps, ok), m in zip(rows, ma):
            w.writerow([e, f"{ret:.2f}", f"{m:.2f}", f"{eps:.4f}", int(ok)])
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.6))
    episodes = [r[0] for r in rows]
    ax.plot(episodes, returns, color="0.75", lw=0.5, label="return")
    ax.plot(episodes, ma, color="C0", lw=2, label=f"{WINDOW}-episode mean")
    ax.axvline(selected, color="C2", lw=1, ls=":", label="the saved network")
    ax.set(xlabel="episode", ylabel="return (30 steps)", title="Double DQN planner, box-door abstract task")
    ax2 = ax.twinx()
    ax2.plot(episodes, [r[2] for r in rows], color="C3", lw=1, ls="--", label="epsilon")
    ax2.set(ylabel="epsilon", ylim=(0, 1.05))
    lines = ax.get_legend_handles_labels(), ax2.get_legend_handles_labels()
    ax.legend(lines[0][0] + lines[1][0], lines[0][1] + lines[1][1], loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "learning_curve.png", dpi=120)
    plt.close(fig)
    return float(ma[-1])


def train(out_dir: str | os.PathLike, seed: int = 0, episodes: int = 2000, resume: bool = False,
          progress: bool = True, command: str | None = None, **overrides) -> dict:
    """Train the planner in the abstract task until ``episodes`` episodes in all; returns a summary.

    Writes to ``out_dir``: checkpoint.pkl (every ``checkpoint_every`` episodes and at the end), weights.npz (the
    selected network, Q in reward units), learning_curve.csv/.png and train.log (appended; ``command`` is logged
    first). ``resume=True`` continues the checkpoint there (same hyper-parameters), with nothing lost;
    ``overrides`` are :class:`Config` fields."""
    out = Path(out_dir)
    cfg = Config(seed=seed, **overrides)
    if episodes < 1:
        raise ValueError(f"episodes must be positive, got {episodes}")
    optimizer, update = make_update(cfg.lr, cfg.gamma, cfg.tau, cfg.huber)
    buffer = ReplayBuffer(cfg.buffer, task.N_OBS)
    ckpt = out / CHECKPOINT
    if resume:
        if not ckpt.exists():
            raise ValueError(f"--resume: no checkpoint {ckpt}")
        with open(ckpt, "rb") as f:
            state = pickle.load(f)
        if state["config"] != dataclasses.asdict(cfg):
            raise ValueError(f"--resume: {ckpt} was trained with other hyper-parameters: {state['config']}")
        params, target, opt_state, best = (jax.tree.map(jnp.asarray, state[k])
                                           for k in ("params", "target", "opt_state", "best"))
        buffer.restore(state["buffer"])
        rng = np.random.default_rng()
        rng.bit_generator.state = state["rng"]
        done, rows, elapsed, n_updates = state["episode"], state["rows"], state["elapsed"], state["updates"]
        best_score, best_episode = state["best_score"], state["best_episode"]
    else:
        out.mkdir(parents=True, exist_ok=True)
        for stale in (ckpt, out / "train.log"):
            stale.unlink(missing_ok=True)
        params = init_params(jax.random.PRNGKey(seed), (task.N_OBS, *cfg.hidden, task.N_ACTIONS))
        target, opt_state, best = params, optimizer.init(params), params
        rng = np.random.default_rng(seed)
        done, rows, elapsed, n_updates = 0, [], 0.0, 0
        best_score, best_episode = -np.inf, 0
    if command:
        _log(out, f"command: {command}")
    start, last_ckpt = time.perf_counter() - elapsed, done
    bar = tqdm(total=episodes, initial=min(done, episodes), desc="train planner", unit="ep", file=sys.stderr,
               disable=not progress, mininterval=1.0)
    while done < episodes:
        n = min(cfg.n_envs, episodes - done)
        eps = epsilon(done + np.arange(n), cfg)
        s = task.spawn(rng, n)
        x = task.encode(task.observe(rng, s))
        ret = np.zeros(n)
        for _ in range(task.STEPS):
            explore = rng.random(n) < eps
            a = np.where(explore, rng.integers(0, task.N_ACTIONS, n), np.asarray(jnp.argmax(_q_jit(params, x), 1)))
            s = task.step(rng, s, a)
            r = task.reward(s)
            buffer.add(obs=x, action=a, reward=cfg.reward_scale * r, next_obs=task.encode(task.noiseless(s)),
                       done=np.zeros(n))  # truncation, not a terminal
            ret, x = ret + r, task.encode(task.observe(rng, s))
            if buffer.size >= cfg.learn_start:
                k = n * cfg.replay_ratio
                params, target, opt_state, _ = update(params, target, opt_state, buffer.sample(rng, k, cfg.batch))
                n_updates += k
        ok = task.delivered(s)
        rows += [(done + i + 1, float(ret[i]), float(eps[i]), bool(ok[i])) for i in range(n)]
        done += n
        if done >= cfg.eps_episodes:  # model selection, on its own fixed episodes
            score = task.evaluate(greedy(target), cfg.select_episodes, seed=[seed, 1], where=None)["mean_return"]
            if score > best_score:
                best, best_score, best_episode = target, score, done
        recent = [r[1] for r in rows[-WINDOW:]]
        bar.update(n)
        bar.set_postfix(mean_return=f"{np.mean(recent):.1f}", eps=f"{eps[-1]:.2f}")
        if done // cfg.checkpoint_every > last_ckpt // cfg.checkpoint_every or done >= episodes:
            last_ckpt, elapsed = done, time.perf_counter() - start
            _save_checkpoint(ckpt, {"config": dataclasses.asdict(cfg), "episode": done, "rows": rows,
                                    "params": _to_numpy(params), "target": _to_numpy(target),
                                    "opt_state": _to_numpy(opt_state), "best": _to_numpy(best),
                                    "best_score": best_score, "best_episode": best_episode,
                                    "buffer": buffer.state(), "rng": rng.bit_generator.state, "elapsed": elapsed,
                                    "updates": n_updates})
            selected = f"episode {best_episode} (greedy mean return {best_score:.1f})" if best_episode else "none yet"
            _log(out, f"episode {done}/{episodes}  mean return (last {WINDOW}) {np.mean(recent):.1f}  "
                      f"success (last {WINDOW}) {np.mean([r[3] for r in rows[-WINDOW:]]):.0%}  "
                      f"epsilon {eps[-1]:.3f}  updates {n_updates}  selected: {selected}  {elapsed:.0f} s")
    bar.close()
    chosen = best if best_episode else target
    save_weights(out / "weights.npz", _rescaled(chosen, 1.0 / cfg.reward_scale), task.fingerprint())
    final = _write_curve(out, rows, best_episode or done)
    evaluation = task.evaluate(greedy(chosen), episodes=100, seed=seed, where="start")
    summary = {"task": "box-door", "out": str(out), "seed": seed, "episodes": done, "updates": n_updates,
               "final_mean_return": round(final, 2), "train_seconds": round(time.perf_counter() - start, 1),
               "selected_episode": best_episode or done, "weights": str(out / "weights.npz"),
               **{f"greedy_{k}": None if evaluation[k] is None else round(evaluation[k], 2)
                  for k in ("success_rate", "mean_steps", "mean_return")}}
    steps = evaluation["mean_steps"] or float("nan")
    _log(out, f"final mean return (last {WINDOW} episodes) {final:.2f}; time taken {summary['train_seconds']:.0f} s "
              f"(all sessions); saved the network of episode {summary['selected_episode']}, abstract task "
              f"{task.fingerprint()}; greedy from the start, 100 episodes: success {evaluation['success_rate']:.0%}, "
              f"mean steps {steps:.1f}, mean return {evaluation['mean_return']:.1f}")
    return summary
