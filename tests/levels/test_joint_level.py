"""The joint level: 0.2 rad set-point steps on each arm joint settle fast without overshoot; the belief filters noise."""

import numpy as np
import pytest

from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.components.gravity import GravityCompensation
from aihgm.levels.joint import ACCELERATION_STD, JointLevel, steady_state_gain
from aihgm.sim.simulator import Simulator
from aihgm.worlds import build_world

ARM_JOINTS = [f"{side}{j}" for side in ("right", "left") for j in ("ShoulderPitch", "ShoulderRoll", "ShoulderYaw", "ElbowPitch")]


def step_response(joint: str, step: float = 0.2, seconds: float = 1.5):
    sim = Simulator(build_world("flat"), seed=1, encoder_noise=1e-3)
    level, gravity = JointLevel.for_simulator(sim), GravityCompensation(sim.joints)
    q_set = np.array([NOMINAL_POSE[n] for n in sim.joints])
    arms = np.array([sim.joints.index(n) for n in ARM_JOINTS])
    i, start = sim.joints.index(joint), 250
    feedforward, trace, lowest = np.zeros(len(sim.joints)), [], np.inf
    for k in range(start + int(seconds / sim.dt)):
        sensed = sim.sense()
        if k == start:
            q_set[i] += step
        if k % 20 == 0 and level.q_hat is not None:  # gravity feedforward at the stability level's 25 Hz
            feedforward[arms] = gravity.torques(level.q_hat, sensed.pelvis_orientation)[arms]
        sim.step(level.step(sensed.q, sensed.dq, q_set, feedforward))
        trace.append(sim.joint_positions()[i])
        lowest = min(lowest, sim.pelvis_position()[2])
    response = (np.array(trace[start:]) - (q_set[i] - step)) / step
    outside = np.flatnonzero(np.abs(response - 1.0) > 0.05)
    settling = 0.0 if len(outside) == 0 else (outside[-1] + 1) * sim.dt
    return settling, response.max() - 1.0, lowest


@pytest.mark.parametrize("joint", ARM_JOINTS)
def test_arm_step_settles_within_0p3s_with_little_overshoot(joint):
    step = -0.2 if joint == "rightShoulderRoll" else 0.2  # stay inside the joint limit (nominal 1.25, upper 1.519)
    settling, overshoot, lowest = step_response(joint, step)
    assert settling < 0.3, f"{joint} settled in {settling:.3f} s"
    assert overshoot < 0.10, f"{joint} overshot by {overshoot:.1%}"
    assert lowest > 1.0  # the robot stays standing


def test_belief_filters_encoder_noise():
    sim = Simulator(build_world("flat", ["noise=0.005,velocity=0.01"]), seed=4)
    level = JointLevel.for_simulator(sim)
    assert 0.0 < level.encoder_gain < 0.2
    q_set = np.array([NOMINAL_POSE[n] for n in sim.joints])
    raw, filtered = [], []
    for _ in range(1000):
        truth = sim.joint_positions()
        q, dq = sim.sense_joints()
        torque = level.step(q, dq, q_set)
        raw.append(q - truth), filtered.append(level.q_hat - truth)
        sim.step(torque)
    assert np.std(filtered[100:]) < 0.3 * np.std(raw[100:])


def test_steady_state_gain_is_the_fixed_point_of_the_riccati_recursion():
    sigma_y, sigma_v, dt = 2e-3, 0.02, 0.002
    gain = steady_state_gain(sigma_y, sigma_v, dt)
    process = (dt * sigma_v) ** 2 + (0.5 * dt**2 * ACCELERATION_STD) ** 2
    variance = 1.0
    for _ in range(20000):  # iterate the scalar Kalman filter to convergence
        prior = variance + process
        k = prior / (prior + sigma_y**2)
        variance = (1 - k) * prior
    assert gain == pytest.approx(k, rel=1e-9)
    assert steady_state_gain(0.0, 0.01, dt) == 1.0


def test_reflex_equals_the_generative_models_policy_mean():
    from aihgm.levels.joint_model import ImpedanceReflex
    from aihgm.components.impedance import default_gains

    joints = tuple(ARM_JOINTS[:4])
    effort = np.array([190.0, 190.0, 65.0, 65.0])
    level = JointLevel(joints, effort)
    rng = np.random.default_rng(0)
    q, dq, q_set = rng.normal(0, 0.5, 4), rng.normal(0, 2, 4), rng.normal(0, 0.5, 4)
    level.update_belief(q, dq)
    gains = default_gains(joints)
    mean = ImpedanceReflex(gains.kp, gains.kd, effort)({"x": np.concatenate([q, dq])}, {"q_set": q_set})
    np.testing.assert_allclose(level.reflex(q_set), np.asarray(mean), rtol=1e-6)


def test_actuator_lag_and_clipping():
    level = JointLevel(("rightElbowPitch",), np.array([65.0]), actuator_time_constant=0.004)
    torque = level.step(np.array([0.0]), np.array([0.0]), np.array([0.01]))
    assert torque[0] == pytest.approx((1 - np.exp(-0.5)) * 1000.0 * 0.01)
    for _ in range(100):
        torque = level.step(np.array([0.0]), np.array([0.0]), np.array([1.0]))
    assert torque[0] == pytest.approx(65.0)  # the effort limit
    with pytest.raises(ValueError, match="noise levels must be >= 0"):
        JointLevel(("rightElbowPitch",), np.array([65.0]), encoder_noise=-1.0)
