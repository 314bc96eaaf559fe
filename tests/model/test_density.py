"""log_joint against independent first-principles NumPy/SciPy computations."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import stats

from aihgm.model import (
    Ascending, Categorical, CategoricalLikelihood, CategoricalPolicy, CategoricalPrior, CategoricalTransition,
    ComponentPolicy, Continuous, Descending, GaussianPrior, HierarchicalModel, Level, LinearGaussian,
    LinearGaussianLikelihood, LinearGaussianTransition, log_joint, sample,
)

RNG = np.random.default_rng(0)


def _stochastic(*shape):
    x = RNG.uniform(0.1, 1.0, size=shape)
    return x / x.sum(axis=0, keepdims=True)


def categorical_model(period=4):
    B_c, D_c, E = _stochastic(2, 2), _stochastic(2), _stochastic(2, 2)
    B_s, D_s, A = _stochastic(3, 3, 2), _stochastic(3), _stochastic(2, 3)
    A_up = _stochastic(2, 3)
    upper = Level("ctx", states=[Categorical("c", 2)], actions=[Categorical("g", 2)],
                  transitions={"c": CategoricalTransition(B_c, ["c"])},
                  initial_states={"c": CategoricalPrior(D_c)},
                  policies={"g": CategoricalPolicy(E, ["c"])},
                  sees=[Categorical("o_up", 2)], period=period)
    lower = Level("fast", states=[Categorical("s", 3)],
                  transitions={"s": CategoricalTransition(B_s, ["s"], control="g")},
                  initial_states={"s": CategoricalPrior(D_s)},
                  sees=[Categorical("o", 2)], likelihoods={"o": CategoricalLikelihood(A, ["s"])})
    model = HierarchicalModel([lower, upper], [Descending("ctx", "fast"),
                                               Ascending("fast", "ctx", "o_up", CategoricalLikelihood(A_up, ["s"]))])
    return model, dict(B_c=B_c, D_c=D_c, E=E, B_s=B_s, D_s=D_s, A=A, A_up=A_up)


def test_categorical_log_joint_matches_first_principles():
    period, T = 4, 24
    model, p = categorical_model(period)
    traj = sample(model, jax.random.PRNGKey(3), T)
    c, g, o_up = (np.asarray(traj["ctx"][k]) for k in ("c", "g", "o_up"))
    s, o = np.asarray(traj["fast"]["s"]), np.asarray(traj["fast"]["o"])
    expected = {
        "ctx/initial/c": np.log(p["D_c"][c[0]]),
        "ctx/transition/c": sum(np.log(p["B_c"][c[k], c[k - 1]]) for k in range(1, len(c))),
        "ctx/policy/g": sum(np.log(p["E"][g[k], c[k]]) for k in range(len(c))),
        "fast/initial/s": np.log(p["D_s"][s[0]]),
        # level-1 transition at tick t uses the upper action held at tick floor(t / period)
        "fast/transition/s": sum(np.log(p["B_s"][s[t], s[t - 1], g[t // period]]) for t in range(1, T)),
        "fast/likelihood/o": sum(np.log(p["A"][o[t], s[t]]) for t in range(T)),
        # ascending: upper tick k sees the lower state at the shared tick k * period
        "fast->ctx": sum(np.log(p["A_up"][o_up[k], s[k * period]]) for k in range(len(c))),
    }
    got = log_joint(model, traj)
    assert set(got) == set(expected) | {"total"}
    for name, value in expected.items():
        assert float(got[name]) == pytest.approx(value, rel=1e-5, abs=1e-5), name
    assert float(got["total"]) == pytest.approx(sum(expected.values()), rel=1e-5)


def test_categorical_log_joint_on_arbitrary_trajectory_and_jit():
    period, T = 4, 12
    model, p = categorical_model(period)
    traj = {"ctx": {"c": jnp.array([1, 0, 1]), "g": jnp.array([0, 0, 1]), "o_up": jnp.array([1, 1, 0])},
            "fast": {"s": jnp.array(RNG.integers(0, 3, T)), "o": jnp.array(RNG.integers(0, 2, T))}}
    s = np.asarray(traj["fast"]["s"])
    got = jax.jit(lambda tr: log_joint(model, tr))(traj)
    want = sum(np.log(p["B_s"][s[t], s[t - 1], [0, 0, 1][t // period]]) for t in range(1, T))
    assert float(got["fast/transition/s"]) == pytest.approx(want, rel=1e-5)


def _mvn(x, mean, precision):
    return stats.multivariate_normal.logpdf(x, mean, np.linalg.inv(precision))


def test_linear_gaussian_log_joint_matches_scipy():
    period, T = 5, 30
    F_z = np.array([[0.9, 0.1], [0.0, 0.8]])
    P_z = np.array([[4.0, 1.0], [1.0, 3.0]])
    K = np.array([[0.5, -0.2], [0.1, 0.3]])
    P_v = 50.0
    F_x = np.array([[0.7, 0.2], [-0.1, 0.6]])
    G_u = np.array([[0.1, 0.0], [0.0, 0.2]])
    H_v = np.array([[0.3, 0.0], [0.1, 0.3]])
    P_x = np.array([[20.0, 2.0], [2.0, 10.0]])
    C_y = np.array([[1.0, 0.5]])
    P_y = np.array([9.0])
    J = np.array([[1.0, 0.0], [0.0, 1.0]])
    P_m = 2.0
    Kp = np.array([[-1.0, 0.0], [0.0, -2.0]])
    upper = Level("top", states=[Continuous("z", 2)], actions=[Continuous("v", 2)],
                  transitions={"z": LinearGaussianTransition("z", F_z, P_z)},
                  initial_states={"z": GaussianPrior([1.0, -1.0], 2.0)},
                  policies={"v": ComponentPolicy(lambda b, c: jnp.asarray(K) @ b["z"], P_v)},
                  sees=[Continuous("m", 2)], period=period)
    lower = Level("bottom", states=[Continuous("x", 2)], actions=[Continuous("u", 2)],
                  transitions={"x": LinearGaussianTransition("x", F_x, P_x, inputs={"u": G_u, "v": H_v})},
                  initial_states={"x": GaussianPrior([0.0, 0.0], [1.0, 4.0])},
                  policies={"u": ComponentPolicy(lambda b, c: jnp.asarray(Kp) @ (b["x"] - c["v"]), 100.0)},
                  initial_actions={"u": GaussianPrior([0.0, 0.0], 1.0)},
                  sees=[Continuous("y", 1)], likelihoods={"y": LinearGaussianLikelihood({"x": C_y}, P_y, offset=[0.5])})
    model = HierarchicalModel([lower, upper], [Descending("top", "bottom"),
                                               Ascending("bottom", "top", "m", LinearGaussianLikelihood({"x": J}, P_m))])
    traj = sample(model, jax.random.PRNGKey(7), T)
    z, v, m = (np.asarray(traj["top"][k], dtype=float) for k in ("z", "v", "m"))
    x, u, y = (np.asarray(traj["bottom"][k], dtype=float) for k in ("x", "u", "y"))
    vt = np.repeat(v, period, axis=0)
    I2 = np.eye(2)
    expected = {
        "top/initial/z": _mvn(z[0], [1.0, -1.0], 2.0 * I2),
        "top/transition/z": sum(_mvn(z[k], F_z @ z[k - 1], P_z) for k in range(1, len(z))),
        "top/policy/v": sum(_mvn(v[k], K @ z[k], P_v * I2) for k in range(len(z))),
        "bottom/initial/x": _mvn(x[0], [0, 0], np.diag([1.0, 4.0])),
        "bottom/transition/x": sum(_mvn(x[t], F_x @ x[t - 1] + G_u @ u[t - 1] + H_v @ vt[t], P_x) for t in range(1, T)),
        "bottom/initial/u": _mvn(u[0], [0, 0], I2),
        "bottom/policy/u": sum(_mvn(u[t], Kp @ (x[t] - vt[t]), 100.0 * I2) for t in range(1, T)),
        "bottom/likelihood/y": sum(stats.norm.logpdf(y[t, 0], C_y[0] @ x[t] + 0.5, 1 / 3.0) for t in range(T)),
        "bottom->top": sum(_mvn(m[k], J @ x[k * period], P_m * I2) for k in range(len(z))),
    }
    got = log_joint(model, traj)
    for name, value in expected.items():
        assert float(got[name]) == pytest.approx(value, rel=2e-4, abs=2e-3), name
    assert float(got["total"]) == pytest.approx(sum(expected.values()), rel=2e-4)


def test_log_joint_rejects_malformed_trajectory():
    from aihgm.model import ModelSpecificationError

    model, _ = categorical_model(4)
    traj = sample(model, jax.random.PRNGKey(0), 8)
    bad = {"ctx": dict(traj["ctx"]), "fast": {**traj["fast"], "s": traj["fast"]["s"][:4]}}
    with pytest.raises(ModelSpecificationError, match="level 'fast', factor 'o'.*expected \\(4,\\)"):
        log_joint(model, bad)


def test_descending_map_with_declared_outputs_matches_scipy():
    """Descending(fn, outputs): the lower level's context is fn(upper action), held over the upper period; here a
    continuous set point W[:, g] and a categorical mode 1 - g, read by an initial prior, a transition and a policy."""
    period, T = 3, 18
    W = np.array([[1.0, -2.0], [0.5, 3.0]])  # set point of each upper action (columns)
    M = np.array([[0.3, -0.4], [0.0, 0.2]])  # action offset per mode
    F, P_x, K, P_u, P_y = np.array([[0.8, 0.1], [0.0, 0.7]]), 30.0, np.array([[-0.5, 0.0], [0.0, -0.5]]), 40.0, 16.0
    B_c, D_c, E = _stochastic(2, 2), _stochastic(2), _stochastic(2, 2)
    upper = Level("plan", states=[Categorical("c", 2)], actions=[Categorical("g", 2)],
                  transitions={"c": CategoricalTransition(B_c, ["c"])}, initial_states={"c": CategoricalPrior(D_c)},
                  policies={"g": CategoricalPolicy(E, ["c"])}, period=period)
    lower = Level("arm", states=[Continuous("x", 2)], actions=[Continuous("u", 2)],
                  transitions={"x": LinearGaussianTransition("x", F, P_x, inputs={"target": 0.2 * np.eye(2)})},
                  initial_states={"x": LinearGaussian({"target": np.eye(2)}, 4.0)},
                  policies={"u": LinearGaussian({"x": K, "mode": M}, P_u)},
                  sees=[Continuous("y", 2)], likelihoods={"y": LinearGaussianLikelihood({"x": np.eye(2)}, P_y)})
    link = Descending("plan", "arm", fn=lambda a: {"target": jnp.asarray(W)[:, a["g"]], "mode": 1 - a["g"]},
                      outputs=[Continuous("target", 2), Categorical("mode", 2)])
    model = HierarchicalModel([lower, upper], [link])
    traj = sample(model, jax.random.PRNGKey(11), T)
    g = np.asarray(traj["plan"]["g"])
    x, u, y = (np.asarray(traj["arm"][k], dtype=float) for k in ("x", "u", "y"))
    target = W[:, np.repeat(g, period)].T  # (T, 2): held over the upper level's period
    mode = 1 - np.repeat(g, period)
    I2 = np.eye(2)
    expected = {
        "arm/initial/x": _mvn(x[0], target[0], 4.0 * I2),
        "arm/transition/x": sum(_mvn(x[t], F @ x[t - 1] + 0.2 * target[t], P_x * I2) for t in range(1, T)),
        "arm/policy/u": sum(_mvn(u[t], K @ x[t] + M[:, mode[t]], P_u * I2) for t in range(T)),
        "arm/likelihood/y": sum(_mvn(y[t], x[t], P_y * I2) for t in range(T)),
    }
    got = log_joint(model, traj)
    for name, value in expected.items():
        assert float(got[name]) == pytest.approx(value, rel=2e-4, abs=2e-3), name
    # the context is a function of the upper actions only: a trajectory with the other action scores differently
    flipped = {"plan": {**traj["plan"], "g": 1 - traj["plan"]["g"]}, "arm": traj["arm"]}
    assert float(log_joint(model, flipped)["arm/transition/x"]) != pytest.approx(expected["arm/transition/x"], rel=1e-3)


def test_transition_reading_the_previous_observation_matches_first_principles():
    """p(s_k | s_{k-1}, o_{k-1}) (categorical, B[s', s, o]) and x_k = F x_{k-1} + G y_{k-1} (Gaussian)."""
    T = 20
    B = _stochastic(3, 3, 2)  # B[s_k, s_{k-1}, o_{k-1}]
    A, D = _stochastic(2, 3), _stochastic(3)
    cat_level = Level("cat", states=[Categorical("s", 3)], sees=[Categorical("o", 2)],
                      transitions={"s": CategoricalTransition(B, ["s", "o"])}, initial_states={"s": CategoricalPrior(D)},
                      likelihoods={"o": CategoricalLikelihood(A, ["s"])})
    model = HierarchicalModel([cat_level])
    traj = sample(model, jax.random.PRNGKey(5), T)
    s, o = np.asarray(traj["cat"]["s"]), np.asarray(traj["cat"]["o"])
    got = log_joint(model, traj)
    want = sum(np.log(B[s[k], s[k - 1], o[k - 1]]) for k in range(1, T))
    assert float(got["cat/transition/s"]) == pytest.approx(want, rel=1e-5)
    assert float(got["cat/likelihood/o"]) == pytest.approx(sum(np.log(A[o[k], s[k]]) for k in range(T)), rel=1e-5)
    # the observation at k, not k-1, would give another number (the test can tell them apart)
    assert want != pytest.approx(sum(np.log(B[s[k], s[k - 1], o[k]]) for k in range(1, T)), rel=1e-3)

    F, G, P_x, P_y = np.array([[0.9, 0.0], [0.1, 0.8]]), np.array([[0.3], [-0.2]]), 25.0, 9.0
    gauss = Level("g", states=[Continuous("x", 2)], sees=[Continuous("y", 1)],
                  transitions={"x": LinearGaussianTransition("x", F, P_x, inputs={"y": G})},
                  initial_states={"x": GaussianPrior([0.5, -0.5], 1.0)},
                  likelihoods={"y": LinearGaussianLikelihood({"x": [[1.0, 1.0]]}, P_y)})
    model = HierarchicalModel([gauss])
    traj = sample(model, jax.random.PRNGKey(6), T)
    x, y = (np.asarray(traj["g"][k], dtype=float) for k in ("x", "y"))
    got = log_joint(model, traj)
    want = sum(_mvn(x[k], F @ x[k - 1] + G @ y[k - 1], P_x * np.eye(2)) for k in range(1, T))
    assert float(got["g/transition/x"]) == pytest.approx(want, rel=2e-4, abs=2e-3)


def test_scalar_mean_is_broadcast_to_the_factor_dimension():
    lv = Level("one", states=[Continuous("x", 2)], transitions={"x": LinearGaussianTransition("x", np.eye(2), 4.0)},
               initial_states={"x": GaussianPrior(0.5, 2.0)})
    model = HierarchicalModel([lv])
    np.testing.assert_array_equal(model.level("one").initial_states["x"].offset, [0.5, 0.5])
    traj = sample(model, jax.random.PRNGKey(1), 6)
    x = np.asarray(traj["one"]["x"], dtype=float)
    assert x.shape == (6, 2)
    got = log_joint(model, traj)
    assert float(got["one/initial/x"]) == pytest.approx(_mvn(x[0], [0.5, 0.5], 2.0 * np.eye(2)), rel=1e-5)


def test_log_joint_checks_categorical_values():
    from aihgm.model import ModelSpecificationError

    model, _ = categorical_model(4)
    traj = sample(model, jax.random.PRNGKey(0), 8)
    out_of_range = {"ctx": dict(traj["ctx"]), "fast": {**traj["fast"], "s": traj["fast"]["s"].at[3].set(3)}}
    with pytest.raises(ModelSpecificationError, match=r"level 'fast', factor 's': value 3 is outside 0\.\.2"):
        log_joint(model, out_of_range)
    negative = {"ctx": {**traj["ctx"], "g": traj["ctx"]["g"].at[0].set(-1)}, "fast": dict(traj["fast"])}
    with pytest.raises(ModelSpecificationError, match=r"level 'ctx', factor 'g': value -1 is outside 0\.\.1"):
        log_joint(model, negative)
    floats = {"ctx": dict(traj["ctx"]), "fast": {**traj["fast"], "o": traj["fast"]["o"].astype(jnp.float32)}}
    with pytest.raises(ModelSpecificationError, match=r"level 'fast', factor 'o': a categorical variable takes integer "
                                                      r"values 0\.\.1; the trajectory has dtype float32"):
        log_joint(model, floats)
    assert np.isfinite(float(log_joint(model, traj)["total"]))
