"""The drives' torque loop: the simulator delivers a commanded torque through a first-order lag, then the limits."""

import numpy as np
import pytest

from aihgm.sim.simulator import ACTUATOR_TIME_CONSTANT, Simulator
from aihgm.worlds import build_world

JOINT, TORQUE = "rightElbowPitch", 5.0  # N·m, well inside the elbow's effort limit


@pytest.fixture(scope="module")
def world():
    return build_world("flat")


@pytest.mark.parametrize("time_constant", [ACTUATOR_TIME_CONSTANT, 0.01])
def test_a_torque_step_approaches_the_command_exponentially(world, time_constant):
    sim = Simulator(world, actuator_time_constant=time_constant)
    j = sim.joints.index(JOINT)
    command = np.zeros(len(sim.joints))
    command[j] = TORQUE
    np.testing.assert_array_equal(sim.applied_torque, 0.0)
    for k in range(1, 31):
        sim.step(command)
        expected = TORQUE * (1.0 - np.exp(-k * sim.dt / time_constant))  # τ(t) = τ_d (1 − e^{−t/T_a})
        assert sim.applied_torque[j] == pytest.approx(expected, abs=1e-9)
        np.testing.assert_array_equal(np.delete(sim.applied_torque, j), 0.0)
        np.testing.assert_array_equal(sim.data.ctrl[sim._actuator], sim.applied_torque)
    sim.applied_torque[j] = 0.0  # a copy: the state is not touched
    assert sim.applied_torque[j] > 0.9 * TORQUE
    sim.reset()
    np.testing.assert_array_equal(sim.applied_torque, 0.0)


def test_no_lag_passes_the_command_through_and_the_lag_is_clipped(world):
    sim = Simulator(world, actuator_time_constant=0.0)
    command = np.linspace(-3.0, 3.0, len(sim.joints))
    sim.step(command)
    np.testing.assert_array_equal(sim.applied_torque, command)
    # beyond the effort limit: the drive saturates there, and its torque decays from the limit (no wind-up)
    j, lagged = sim.joints.index(JOINT), Simulator(world)
    beyond = np.zeros(len(sim.joints))
    beyond[j] = 10 * sim.effort[j]
    for _ in range(2):  # (a few steps more and the light forearm reaches its velocity limit: no torque then)
        lagged.step(beyond)
        np.testing.assert_array_equal(lagged.applied_torque, np.minimum(beyond, lagged.effort))
    lagged.step(np.zeros(len(sim.joints)))
    assert lagged.applied_torque[j] == pytest.approx(lagged.effort[j] * np.exp(-lagged.dt / ACTUATOR_TIME_CONSTANT), abs=1e-9)


@pytest.mark.parametrize("bad", [-0.001, float("nan"), float("inf")])
def test_a_bad_time_constant_is_refused(world, bad):
    with pytest.raises(ValueError, match="actuator_time_constant must be a finite time >= 0 s"):
        Simulator(world, actuator_time_constant=bad)
