"""The joint level as an explicit generative model: the impedance reflex is its policy prior."""

import jax
import numpy as np
import pytest

from aihgm.components.impedance import default_gains, impedance_torque
from aihgm.levels.joint_model import joint_level
from aihgm.model import (Continuous, Descending, GaussianPrior, HierarchicalModel, Level, LinearGaussianTransition,
                         log_joint, sample)
from aihgm.model.policies import ComponentPolicy

ARM = ("rightShoulderPitch", "rightShoulderRoll", "rightShoulderYaw", "rightElbowPitch")
SET_POINT = np.array([0.1, 1.3, 0.2, 1.0])


def two_levels():
    stability = Level(
        "stability", states=[Continuous("posture", 4)], actions=[Continuous("q_set", 4)],
        transitions={"posture": LinearGaussianTransition("posture", F=np.eye(4), precision=1e8)},
        initial_states={"posture": GaussianPrior(SET_POINT, 1e8)},
        policies={"q_set": ComponentPolicy(lambda belief, context: belief["posture"], precision=1e8)}, period=20)
    return HierarchicalModel([joint_level(ARM), stability], [Descending("stability", "joint")])


def test_reflex_policy_samples_the_impedance_torque_and_tracks_the_set_point():
    model = two_levels()
    assert "joint/component/torque" in model.parts()
    traj = sample(model, jax.random.PRNGKey(0), 2000)
    joint = traj["joint"]
    x, torque, q_set = np.asarray(joint["x"]), np.asarray(joint["torque"]), np.asarray(joint["q_set"])
    gains = default_gains(ARM)
    effort = np.array([190.0, 190.0, 65.0, 65.0])
    expected = impedance_torque(q_set, x[:, :4], x[:, 4:], gains.kp, gains.kd, effort)
    assert np.abs(torque - expected).max() < 1.0  # policy precision 100 → σ = 0.1 N·m
    error = x[-500:, :4] - SET_POINT  # the reflex holds each joint at its set point, up to the model's noise
    assert np.abs(error.mean(axis=0)).max() < 0.005 and np.abs(error).max() < 0.03
    assert np.abs(x[0, :4] - SET_POINT).max() > 0.05  # it started elsewhere (the nominal pose)
    terms = log_joint(model, traj)
    assert np.isfinite(float(terms["total"])) and "joint/policy/torque" in terms


def test_cutting_the_reflex_precision_changes_only_its_term():
    model = two_levels()
    traj = sample(model, jax.random.PRNGKey(1), 200)
    base = log_joint(model, traj)
    weaker = log_joint(model.replace("joint/precision/torque", 1.0), traj)
    changed = {k for k in base if not np.isclose(float(base[k]), float(weaker[k]))}
    assert changed == {"joint/policy/torque", "total"}
