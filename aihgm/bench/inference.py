"""One discrete agent step -- state inference (FPI) + policy inference (EFE) + action -- aihgm vs pymdp.

``aihgm bench inference [--quick] [--json]`` builds one random categorical model (two factors, two modalities,
non-trivial dependency lists, 4 policies), jits one agent step for :class:`aihgm.interop.pymdp.Agent` and, when
it is installed, for ``pymdp.agent.Agent`` on the same arrays, and times both at batch 1, 64 and 1024 in the same
process. ``ratio`` is aihgm time / pymdp time (below 1: aihgm faster). Logs go to stderr.
"""

from __future__ import annotations

import importlib.metadata
import sys
import time

import numpy as np

BATCHES = (1, 64, 1024)
NUM_STATES = [4, 3]
NUM_CONTROLS = [4, 1]
NUM_OBS = [4, 3]
A_DEPS = [[0], [0, 1]]
B_DEPS = [[0], [0, 1]]
NUM_ITER = 16


def _log(msg: str) -> None:
    sys.stderr.write(f"[bench inference] {msg}\n")
    sys.stderr.flush()


def _model(seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)

    def norm(shape):
        x = rng.gamma(0.7, size=shape) + 1e-3
        return (x / x.sum(axis=0, keepdims=True)).astype(np.float32)

    A = [norm((no,) + tuple(NUM_STATES[f] for f in deps)) for no, deps in zip(NUM_OBS, A_DEPS)]
    B = [norm((NUM_STATES[f],) + tuple(NUM_STATES[d] for d in deps) + (NUM_CONTROLS[f],)) for f, deps in enumerate(B_DEPS)]
    C = [rng.normal(size=no).astype(np.float32) for no in NUM_OBS]
    D = [norm((n,)) for n in NUM_STATES]
    return dict(A=A, B=B, C=C, D=D, A_dependencies=A_DEPS, B_dependencies=B_DEPS, num_controls=NUM_CONTROLS)


def _time(fn, args, reps: int, rounds: int) -> float:
    """Best over ``rounds`` of the mean wall time of ``reps`` blocked calls, in seconds (the minimum is the
    estimate least disturbed by other processes on a shared machine)."""
    import jax

    jax.block_until_ready(fn(*args))  # compile
    jax.block_until_ready(fn(*args))
    samples = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(reps):
            out = fn(*args)
        jax.block_until_ready(out)
        samples.append((time.perf_counter() - t0) / reps)
    return float(np.min(samples))


def _time_pair(fn, args_a, args_b, reps: int, rounds: int) -> tuple[float, float]:
    """Like :func:`_time` for two argument sets, with their rounds interleaved (A B A B ...) so that load from
    other processes hits both alike."""
    import jax

    for args in (args_a, args_b):
        jax.block_until_ready(fn(*args))
        jax.block_until_ready(fn(*args))
    best = [float("inf"), float("inf")]
    for _ in range(rounds):
        for i, args in enumerate((args_a, args_b)):
            t0 = time.perf_counter()
            for _ in range(reps):
                out = fn(*args)
            jax.block_until_ready(out)
            best[i] = min(best[i], (time.perf_counter() - t0) / reps)
    return best[0], best[1]


def _step_fn():
    import jax

    @jax.jit
    def step(agent, obs, key):
        qs = agent.infer_states(obs, agent.D)
        q_pi, neg_efe = agent.infer_policies(qs)
        keys = jax.random.split(key, agent.batch_size)
        return agent.sample_action(q_pi, rng_key=keys), q_pi

    return step


def run(quick: bool = False) -> dict:
    import jax
    import jax.numpy as jnp

    from aihgm.interop.pymdp import Agent

    try:
        from pymdp.agent import Agent as PymdpAgent

        pymdp_version = importlib.metadata.version("inferactively-pymdp")
    except ImportError:
        PymdpAgent, pymdp_version = None, None
        _log("pymdp is not installed: reporting aihgm only")

    model = _model()
    reps, rounds = (20, 5) if quick else (100, 15)
    step = _step_fn()
    key = jax.random.PRNGKey(0)
    rows = []
    for batch in BATCHES:
        rng = np.random.default_rng(batch)
        obs = [jnp.asarray(rng.integers(0, n, size=batch)) for n in NUM_OBS]
        ours = Agent(**model, batch_size=batch, num_iter=NUM_ITER)
        r = reps if batch < 1024 else max(reps // 5, 5)
        if PymdpAgent is None:
            t_ours = _time(step, (ours, obs, key), r, rounds)
        else:
            theirs = PymdpAgent(**{k: ([jnp.asarray(x) for x in v] if k in "ABCD" else v) for k, v in model.items()},
                                batch_size=batch, num_iter=NUM_ITER)
            t_ours, t_theirs = _time_pair(step, (ours, obs, key), (theirs, obs, key), r, rounds)
        row = {"batch": batch, "aihgm_ms": round(t_ours * 1e3, 4), "aihgm_us_per_agent": round(t_ours * 1e6 / batch, 3)}
        if PymdpAgent is not None:
            a1, q1 = step(ours, obs, key)
            a2, q2 = step(theirs, obs, key)
            row.update({
                "pymdp_ms": round(t_theirs * 1e3, 4),
                "pymdp_us_per_agent": round(t_theirs * 1e6 / batch, 3),
                "ratio": round(t_ours / t_theirs, 3),
                "max_abs_diff_q_pi": float(jnp.abs(q1 - q2).max()),
            })
        _log(str(row))
        rows.append(row)
    out = {
        "benchmark": "inference",
        "step": "infer_states (fpi, 16 iterations) + infer_policies (EFE) + sample_action, jitted",
        "model": {"num_states": NUM_STATES, "num_controls": NUM_CONTROLS, "num_obs": NUM_OBS,
                  "A_dependencies": A_DEPS, "B_dependencies": B_DEPS, "num_policies": int(np.prod(NUM_CONTROLS))},
        "device": str(jax.devices()[0]),
        "quick": quick,
        "results": rows,
        "pymdp": pymdp_version if pymdp_version else "missing (pip install inferactively-pymdp to compare)",
    }
    if PymdpAgent is not None:
        out["aihgm_at_least_as_fast_everywhere"] = all(r["ratio"] <= 1.0 for r in rows)
    return out
