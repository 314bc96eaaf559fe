"""Reaching on the standing robot: MPC + IK + impedance; smoother than sending the target straight to IK."""

import numpy as np
import pytest

from aihgm.tasks import run_task


@pytest.fixture(scope="module")
def mpc_and_direct(tmp_path_factory):
    out = tmp_path_factory.mktemp("reach")
    targets = {"right": "0.45,-0.25,0.05", "left": "0.4,0.3,-0.05"}
    mpc = run_task("reach", out_dir=str(out / "mpc"), extra={**targets, "planner": "mpc"})
    direct = run_task("reach", out_dir=str(out / "direct"), extra={**targets, "planner": "direct"})
    return mpc, direct, out


def test_both_hands_reach_within_2cm_in_3s_and_hold(mpc_and_direct):
    mpc, _, out = mpc_and_direct
    assert mpc["success"] and not mpc["fell"]
    assert mpc["target_reachable"] == {"right": True, "left": True}
    assert mpc["reached_and_held_from_s"] <= 3.0
    assert max(mpc["final_error_m"].values()) < 0.02
    assert (out / "mpc" / "reach.png").stat().st_size > 10_000


def test_mpc_paths_are_far_smoother_than_direct_ik(mpc_and_direct):
    mpc, direct, _ = mpc_and_direct
    assert mpc["peak_jerk_mps3"]["measured"] * 10 < direct["peak_jerk_mps3"]["measured"]


def test_world_frame_targets_and_bad_input(tmp_path):
    """A world-frame target is converted once, at the reach's start, with the pelvis pose the stability level
    believes in (leg odometry and the IMU): it agrees with the true pelvis frame then to 1 cm."""
    from aihgm.robot.runner import Runner
    from aihgm.tasks.reach import SETTLE_S, Reach, true_pelvis_frame

    target = np.array([0.45, -0.25, 1.13])
    runner = Runner(Reach(right=target, frame="world"), duration=3.5, out_dir=str(tmp_path))
    truth = None
    while runner.step():
        if truth is None and runner.sim.time >= SETTLE_S - 1e-9:  # the tick at which the reach starts
            truth = true_pelvis_frame(runner.sim, target)
    summary = runner.summary()
    assert summary["success"]
    assert np.allclose(summary["targets_pelvis_frame"]["right"], truth, atol=0.01)
    with pytest.raises(ValueError, match="--right must be X,Y,Z"):
        run_task("reach", out_dir=str(tmp_path), extra={"right": "0.4,a,0"})
    with pytest.raises(ValueError, match="outside the right arm.s reachable workspace"):
        run_task("reach", out_dir=str(tmp_path), extra={"right": "3,0,0"})


@pytest.mark.parametrize("right", ["0.6,-0.25,0.05", "0.4,-0.2,0.5"])
def test_a_far_forward_reach_keeps_the_robot_up(tmp_path, right):
    """Each of these tipped a fixed leg posture onto its toes (the arm moves the CoM forward; fell at 4.6 and 4.1 s):
    the walker's DCM feedback at the legs keeps the CoM over the feet."""
    summary = run_task("reach", out_dir=str(tmp_path), extra={"right": right})
    assert summary["success"] and not summary["fell"] and summary["final_error_m"]["right"] < 0.01
