"""A short walking run through the task module: it steps forward, its estimate follows the truth, and it reports."""

import numpy as np

from aihgm.tasks import walk


def test_short_walk_reaches_its_target_and_reports(tmp_path):
    """A real walk: 1.5 m straight ahead, to success (pelvis within 0.25 m, standing), no fall, in under a minute."""
    summary = walk.run(seed=0, out_dir=str(tmp_path), extra={"target": "1.5,0"})
    assert summary["success"] and not summary["fell"]
    assert summary["final_error_m"] < 0.15
    assert summary["steps"] >= 4
    assert summary["time_to_target_s"] < 10.0 and summary["mean_speed_m_s"] > 0.15
    for key in ("success", "time_to_target_s", "mean_speed_m_s", "final_error_m", "real_time_factor"):
        assert key in summary
    assert (tmp_path / "com_and_hip_pitch.png").exists() and (tmp_path / "summary.json").exists()


def test_walk_with_a_turn_reaches_a_target_to_the_side(tmp_path):
    summary = walk.run(seed=1, out_dir=str(tmp_path), extra={"target": "0.5,1.2"})
    assert summary["success"] and not summary["fell"]


def test_walker_estimate_follows_ground_truth_and_torques_stay_in_limits():
    run = walk.WalkRun(seed=1)
    run.walker.set_target(1.5, 0.0)
    err = []
    for _ in range(1000):  # 2 s
        run.step()
        if run.k % 20 == 1:
            err.append(np.linalg.norm(run.walker.state.pelvis[:2] - run.sim.pelvis_position()[:2]))
            prop = run.sim.sense()
            assert np.all(np.abs(run.cmd.torque(prop.q, prop.dq, 0.002, run.sim.effort)) <= run.sim.effort)
    assert max(err) < 0.03


def test_target_parsing():
    assert walk.parse_target("1,-2") == (1.0, -2.0)
    assert walk.parse_target(None) == walk.DEFAULT_TARGET
    import pytest

    with pytest.raises(ValueError):
        walk.parse_target("1;2")


def test_push_from_the_front_while_walking_is_caught_by_stepping(tmp_path):
    """The paper's push (J = 100, 66.7 N·s) from the front at 3 s while walking 4 m: the capture-point step
    adjustment re-aims the swing foot, the robot stays up and still reaches its target."""
    summary = walk.run(seed=0, out_dir=str(tmp_path), extra={"target": "4,0"}, perturbations=["push=100,from=front,at=3"])
    assert not summary["fell"] and summary["success"]
