"""The joint level: 0.2 rad set-point steps on each arm joint settle fast without overshoot; the belief filters noise."""

import numpy as np
import pytest

from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.components.gravity import GravityCompensation
from aihgm.levels.joint import JointLevel
from aihgm.sim.simulator import Simulator
from aihgm.worlds import build_world

ARM_JOINTS = [f"{side}{j}" for side in ("right", "left") for j in ("ShoulderPitch", "ShoulderRoll", "ShoulderYaw", "ElbowPitch")]


def step_response(joint: str, step: float = 0.2, seconds: float = 1.5):
    sim = Simulator(build_world("flat"), seed=1, encoder_noise=1e-3)
    level, gravity = JointLevel(sim.joints, sim.effort), GravityCompensation(sim.joints)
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
    sim = Simulator(build_world("flat"), seed=4, encoder_noise=5e-3)
    level = JointLevel(sim.joints, sim.effort)
    q_set = np.array([NOMINAL_POSE[n] for n in sim.joints])
    raw, filtered = [], []
    for _ in range(1000):
        sensed, truth = sim.sense(), sim.joint_positions()
        torque = level.step(sensed.q, sensed.dq, q_set)
        raw.append(sensed.q - truth), filtered.append(level.q_hat - truth)
        sim.step(torque)
    assert np.std(filtered[100:]) < 0.6 * np.std(raw[100:])


def test_actuator_lag_and_clipping():
    level = JointLevel(("rightElbowPitch",), np.array([65.0]), actuator_time_constant=0.004)
    torque = level.step(np.array([0.0]), np.array([0.0]), np.array([0.01]))
    assert torque[0] == pytest.approx((1 - np.exp(-0.5)) * 1000.0 * 0.01)
    for _ in range(100):
        torque = level.step(np.array([0.0]), np.array([0.0]), np.array([1.0]))
    assert torque[0] == pytest.approx(65.0)  # the effort limit
    with pytest.raises(ValueError, match="encoder_gain"):
        JointLevel(("rightElbowPitch",), np.array([65.0]), encoder_gain=0.0)
