"""pytest-benchmark timings of the hot paths (``pytest tests/benchmarks --benchmark-enable`` to measure).

The default test run disables timing (``--benchmark-disable``) and executes each body once, as a smoke test. Each
benchmark pairs the component with its baseline in the same group, so the report reads as ratios.
"""

import mujoco
import numpy as np
import pytest

from aihgm.components.arm_ik import HandIK
from aihgm.components.min_jerk_mpc import MinimumJerkMPC
from aihgm.sim.simulator import Simulator
from aihgm.worlds import build_world


@pytest.fixture(scope="module")
def sim():
    return Simulator(build_world("flat"))


@pytest.mark.benchmark(group="500 Hz tick")
def test_raw_mj_step(benchmark, sim):
    benchmark(mujoco.mj_step, sim.model, sim.data)


@pytest.mark.benchmark(group="500 Hz tick")
def test_standing_step_through_the_robots_model(benchmark, tmp_path):
    from aihgm.robot.runner import Runner
    from aihgm.tasks.stand import Stand

    runner = Runner(Stand(), duration=1000.0, out_dir=str(tmp_path))
    benchmark(runner.step)


@pytest.mark.benchmark(group="25 Hz arm tick")
def test_min_jerk_mpc_six_axes(benchmark):
    mpc = MinimumJerkMPC(dt=0.04, horizon_max=50, v_bounds=(-1.0, 1.0), n_axes=6).prepare()
    state = np.zeros((6, 3))
    target = np.array([0.3, -0.2, 0.1, 0.3, 0.2, 0.1])
    plan = benchmark(mpc.plan, state, target, 2.0)
    assert np.all(np.isfinite(plan.positions))


@pytest.mark.benchmark(group="25 Hz arm tick")
def test_hand_ik_warm_started(benchmark):
    ik = HandIK()
    targets = {"right": np.array([0.45, -0.25, 0.05]), "left": np.array([0.45, 0.25, 0.05])}
    start = ik.solve(targets).q
    nudged = {side: t + 0.01 for side, t in targets.items()}
    result = benchmark(ik.solve, nudged, None, start)
    assert result.reachable
