"""The joint level's fast form (NumPy, 2 ms path) against its JAX form: the same Kalman scheme, to 1e-6."""

from __future__ import annotations

import dataclasses

import jax
import numpy as np

from aihgm.messages.hierarchy import rollout
from aihgm.model import HierarchicalModel
from aihgm.robot.joint import JointBelief
from aihgm.robot.model import JOINT, valkyrie_hierarchy
from aihgm.sim.sensors import SensorNoise


def _joint_only(model):
    """The joint level alone (no actions, so no context from above): what the JAX scheduler inverts."""
    lv = dataclasses.replace(model.level(JOINT), actions=(), policies={})
    return HierarchicalModel([lv])


def _trajectory(n, T, dt, noise, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(T)[:, None] * dt
    freq, phase = rng.uniform(0.5, 3.0, n), rng.uniform(0, 2 * np.pi, n)
    q = 0.3 * np.sin(2 * np.pi * freq * t + phase)
    dq = 0.3 * 2 * np.pi * freq * np.cos(2 * np.pi * freq * t + phase)
    return q + noise.encoder * rng.normal(size=q.shape), dq + noise.velocity * rng.normal(size=q.shape)


def test_fast_joint_belief_equals_the_jax_kalman_level():
    noise = SensorNoise()
    model = valkyrie_hierarchy(noise=noise)
    n, T, dt = 23, 300, 0.002
    y_q, y_v = _trajectory(n, T, dt, noise)
    fast = JointBelief(model, capacity=T)
    means = []
    for k in range(T):
        fast.update(y_q[k], y_v[k])
        means.append(np.concatenate([fast.q, fast.dq]))
    obs = {JOINT: {"encoders": y_q.astype(np.float32), "velocity": y_v.astype(np.float32)}}
    _, records = rollout(_joint_only(model), obs, jax.random.PRNGKey(0))
    ref = np.asarray(records[JOINT]["posterior"]["mean"], float)
    assert fast.converged
    # 1e-6 absolute, or float32 rounding of the JAX form (its second tick, under the vague initial prior: 1.4e-6)
    np.testing.assert_allclose(np.array(means), ref, atol=1e-6, rtol=1e-5)
    reads = fast.readouts()
    # free energies of a few hundred nats: the JAX form's float32 log-determinants over 46 dimensions give ~1e-5 relative
    np.testing.assert_allclose(reads["free_energy"], np.asarray(records[JOINT]["free_energy"]), rtol=1e-4)
    np.testing.assert_allclose(reads["complexity"], np.asarray(records[JOINT]["complexity"]), rtol=1e-4)
    # the innovations (prediction errors), to the JAX form's rounding above; weighted by the encoders' precision 1e6 they are those times 1e6
    np.testing.assert_allclose(reads["errors/encoders"], np.asarray(records[JOINT]["errors"]["encoders"]), atol=2e-6)
    np.testing.assert_allclose(reads["weighted_errors/encoders"], model.get("joint/precision/encoders") * reads["errors/encoders"])
