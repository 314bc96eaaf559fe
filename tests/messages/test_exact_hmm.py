"""Exact filtering on factorised states against NumPyro's enumeration (funsor) of the same model."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from conftest import random_model

numpyro = pytest.importorskip("numpyro")
pytest.importorskip("funsor")
import numpyro.distributions as dist  # noqa: E402
from numpyro.contrib.funsor import config_enumerate, enum, log_density, markov  # noqa: E402

from aihgm.messages import categorical as cat  # noqa: E402

MODEL = dict(num_states=[3, 2, 2], num_controls=[2, 1, 2], num_obs=[3, 2], A_deps=[[2, 0], [1]], B_deps=[[0], [0, 1], [2, 1]])


def _numpyro_log_marginal(A, B, D, obs, acts, A_deps, B_deps) -> float:
    T = obs[0].shape[0]

    def model():
        prev = None
        for t in markov(range(T)):
            s = []
            for f in range(len(D)):
                if t == 0:
                    probs = D[f]
                else:
                    b = jnp.moveaxis(B[f][..., acts[t - 1, f]], 0, -1)
                    probs = b[tuple(prev[d] for d in B_deps[f])]
                s.append(numpyro.sample(f"s{f}_{t}", dist.Categorical(probs)))
            for m, deps in enumerate(A_deps):
                probs = jnp.moveaxis(A[m], 0, -1)[tuple(s[d] for d in deps)]
                numpyro.sample(f"o{m}_{t}", dist.Categorical(probs), obs=obs[m][t])
            prev = s

    lp, _ = log_density(enum(config_enumerate(model), first_available_dim=-1), (), {}, {})
    return float(lp)


def _brute_force_filter(A, B, D, obs, acts, A_deps, B_deps):
    """p(s_t | o_{1:t}) on the joint grid and ln p(o_t | o_{1:t-1}), by summing p(s_{1:t}, o_{1:t}) over every path."""
    import itertools

    A, B, D = [np.asarray(a, float) for a in A], [np.asarray(b, float) for b in B], [np.asarray(d, float) for d in D]
    obs, acts = [np.asarray(o) for o in obs], np.asarray(acts)
    grid = list(itertools.product(*(range(len(d)) for d in D)))
    T = obs[0].shape[0]

    def lik(s, t):
        return np.prod([A[m][(obs[m][t],) + tuple(s[f] for f in deps)] for m, deps in enumerate(A_deps)])

    def trans(s_prev, s, t):
        return np.prod([B[f][(s[f],) + tuple(s_prev[d] for d in deps) + (acts[t - 1, f],)] for f, deps in enumerate(B_deps)])

    filtered, log_ev, prev_total = [], [], 1.0
    for t in range(T):
        joint = np.zeros(tuple(len(d) for d in D))
        for path in itertools.product(grid, repeat=t + 1):
            p = np.prod([D[f][path[0][f]] for f in range(len(D))]) * lik(path[0], 0)
            for k in range(1, t + 1):
                p *= trans(path[k - 1], path[k], k) * lik(path[k], k)
            joint[path[-1]] += p
        total = joint.sum()
        filtered.append(joint / total)
        log_ev.append(np.log(total / prev_total))
        prev_total = total
    return np.stack(filtered), np.asarray(log_ev)


@pytest.mark.parametrize("T", [1, 3])
def test_hmm_filter_log_marginal_matches_numpyro_enumeration(T):
    m = random_model(7, **MODEL)
    rng = np.random.default_rng(T)
    A, B, D = ([jnp.asarray(x) for x in m[k]] for k in ("A", "B", "D"))
    obs = [jnp.asarray(rng.integers(0, n, size=T)) for n in m["num_obs"]]
    acts = jnp.asarray(np.stack([rng.integers(0, n, size=T - 1) for n in m["num_controls"]], -1)).reshape(T - 1, 3)
    res = cat.hmm_filter(A, B, D, obs, acts, m["A_dependencies"], m["B_dependencies"])
    ref = _numpyro_log_marginal(A, B, D, obs, acts, m["A_dependencies"], m["B_dependencies"])
    np.testing.assert_allclose(float(res.marginal_loglik), ref, atol=1e-4, rtol=1e-5)
    assert res.filtered_joint.shape == (T, 3, 2, 2)
    # every step's filtered joint and marginals against brute-force enumeration of all state paths
    joint_ref, log_ev_ref = _brute_force_filter(A, B, D, obs, acts, m["A_dependencies"], m["B_dependencies"])
    np.testing.assert_allclose(np.asarray(res.filtered_joint), joint_ref, atol=1e-5)
    np.testing.assert_allclose(np.asarray(res.log_evidence), log_ev_ref, atol=1e-4)
    for f in range(3):
        axes = tuple(1 + g for g in range(3) if g != f)
        np.testing.assert_allclose(np.asarray(res.filtered_marginals[f]), joint_ref.sum(axis=axes), atol=1e-5)
    np.testing.assert_allclose(np.asarray(res.filtered_joint.reshape(T, -1).sum(-1)), 1.0, atol=1e-5)
    if T == 1:  # one step: exact_posterior gives the same evidence and marginals
        marg, _, log_z = cat.exact_posterior(A, [o[0] for o in obs], D, m["A_dependencies"])
        np.testing.assert_allclose(float(log_z), ref, atol=1e-4)
        for f in range(3):
            np.testing.assert_allclose(np.asarray(marg[f]), np.asarray(res.filtered_marginals[f][0]), atol=1e-5)


def test_fpi_is_a_bound_that_exact_attains():
    """The mean-field FPI free energy upper-bounds -ln p(o); exact Bayes (one factor) attains it."""
    from aihgm.messages.free_energy import categorical_free_energy

    m = random_model(8, **MODEL)
    A, D = [jnp.asarray(x) for x in m["A"]], [jnp.asarray(x) for x in m["D"]]
    obs = [jnp.asarray(1), jnp.asarray(0)]
    _, _, log_z = cat.exact_posterior(A, obs, D, m["A_dependencies"])
    qs = cat.fpi(A, obs, D, m["A_dependencies"], num_iter=32)
    F = categorical_free_energy(qs, D, A, obs, m["A_dependencies"]).free_energy
    assert float(F) >= -float(log_z) - 1e-5
    m1 = random_model(9, num_states=[4], num_controls=[1], num_obs=[3], A_deps=[[0]], B_deps=[[0]])
    A1, D1 = [jnp.asarray(m1["A"][0])], [jnp.asarray(m1["D"][0])]
    q1 = cat.fpi(A1, [jnp.asarray(2)], D1, [[0]])
    _, _, lz1 = cat.exact_posterior(A1, [jnp.asarray(2)], D1, [[0]])
    F1 = categorical_free_energy(q1, D1, A1, [jnp.asarray(2)], [[0]]).free_energy
    np.testing.assert_allclose(float(F1), -float(lz1), atol=1e-5)
