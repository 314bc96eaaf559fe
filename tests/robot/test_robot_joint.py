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


def test_the_fast_reflex_is_the_reflex_law_and_inverts_the_drives_lag():
    from aihgm.messages.gaussian import reflex_torque
    from aihgm.robot.joint import ReflexArc, reflex_parameters
    from aihgm.sim.simulator import Simulator
    from aihgm.worlds import build_world

    model = valkyrie_hierarchy()
    kp, effort, gain = reflex_parameters(model)
    rng = np.random.default_rng(1)
    q, dq, q_set, dq_set = (rng.normal(0, 0.3, 23) for _ in range(4))
    tau_ff, kd = rng.normal(0, 5, 23), rng.uniform(1, 30, 23)
    arc = ReflexArc(kp, effort, gain, 0.002, actuator_time_constant=0.0)
    arc.hold(q_set, dq_set, tau_ff, kd)
    for remaining in (0.03, 0.0):
        expected = reflex_torque(q, dq, q_set - dq_set * remaining, kp, kd, effort, dq_set, tau_ff)
        np.testing.assert_allclose(arc.command(np.stack([q, dq]), remaining), expected, rtol=1e-12, atol=1e-9)
    # with the drives' lag modelled, the simulator's drives deliver τ_d itself from the first step (within limits)
    sim = Simulator(build_world("flat"), seed=0)
    arc = ReflexArc(kp, effort, gain, sim.dt)
    arc.hold(q_set, dq_set, 0.01 * tau_ff, kd)
    for _ in range(3):
        x = np.stack([q, dq])
        want = np.clip(arc.desired(x, 0.0), -effort, effort)
        sim.step(arc.command(x, 0.0))
        inside = np.abs(want) < 0.3 * effort
        np.testing.assert_allclose(sim.applied_torque[inside], want[inside], rtol=1e-9, atol=1e-9)
