"""Walking through the robot's model (the walk task of the one runner): it steps forward, its belief follows the
truth, it carries, and it reports."""

import json

import numpy as np
import pytest

from aihgm.robot.runner import Runner
from aihgm.tasks import run_task, walk


def test_short_walk_reaches_its_target_and_reports(tmp_path):
    """A real walk: 1.5 m straight ahead, to success (pelvis within 0.25 m, standing), no fall, in under a minute."""
    summary = run_task("walk", seed=0, out_dir=str(tmp_path), extra={"target": "1.5,0"})
    assert summary["success"] and not summary["fell"]
    assert summary["final_error_m"] < 0.15
    assert summary["steps"] >= 4
    assert summary["blocked_swings"] == 0  # no normal swing is taken for one blocked by an obstacle
    assert summary["time_to_target_s"] < 10.0 and summary["mean_speed_m_s"] > 0.15
    for key in ("success", "time_to_target_s", "mean_speed_m_s", "final_error_m", "real_time_factor", "free_energy"):
        assert key in summary
    for name in ("com_and_hip_pitch.png", "summary.json", "records.npz", "free_energy.png"):
        assert (tmp_path / name).exists()


def test_walk_with_a_turn_reaches_a_target_to_the_side(tmp_path):
    summary = run_task("walk", seed=1, out_dir=str(tmp_path), extra={"target": "0.5,1.2"})
    assert summary["success"] and not summary["fell"]


def test_the_stability_levels_belief_follows_ground_truth_and_torques_stay_in_limits(tmp_path):
    runner = Runner(walk.Walk((1.5, 0.0)), seed=1, duration=2.0, out_dir=str(tmp_path))
    err = []
    while runner.step():
        if runner.k % 20 == 1:
            walker, sim = runner.task.walker, runner.sim
            err.append(np.linalg.norm(walker.state.pelvis[:2] - sim.pelvis_position()[:2]))
            assert np.all(np.abs(sim.applied_torque) <= sim.effort + 1e-9)
    assert max(err) < 0.03


def test_target_parsing():
    assert walk.parse_target("1,-2") == (1.0, -2.0)
    assert walk.parse_target(None) == walk.DEFAULT_TARGET
    with pytest.raises(ValueError):
        walk.parse_target("1;2")


def test_push_from_the_front_while_walking_is_caught_by_stepping(tmp_path):
    """The paper's push (J = 100, 66.7 N·s) from the front at 3 s while walking 4 m: the capture-point step
    adjustment re-aims the swing foot, the robot stays up and still reaches its target."""
    summary = run_task("walk", seed=0, out_dir=str(tmp_path), extra={"target": "4,0"},
                       perturbations=["push=100,from=front,at=3"])
    assert not summary["fell"] and summary["success"]


@pytest.mark.parametrize("kg, known", [(5.0, True), (3.0, False)])
def test_walks_carrying_a_load_with_the_arms_reaching_forward(tmp_path, kg, known):
    """The arm component (min-jerk MPC + IK) holds both palms 0.45 m in front of the pelvis while the walker goes
    2.5 m with a load in the hands: 5 kg the robot's model knows of, or 3 kg it does not (feedback alone)."""
    hands = {"right": (0.45, -0.25, 0.05), "left": (0.45, 0.25, 0.05)}
    runner = Runner(walk.Walk((2.5, 0.0), hands=hands, load_known=known), seed=1, perturbations=[f"load={kg}"],
                    out_dir=str(tmp_path))
    assert runner.task.walker.kin.mass == pytest.approx(runner.sim.model.body_subtreemass[1] - (0.0 if known else kg))
    summary = runner.run()
    assert summary["success"] and not summary["fell"]
    assert max(summary["hand_error_m"].values()) < 0.03


def test_carrying_is_what_the_task_holds_out_its_hands_for_not_the_perturbations_declaration(tmp_path):
    """The walker takes its carrying steps when the task holds its hands out (or its model has a load in them); a
    load the robot's model lacks does not tell it anything by being declared."""
    from aihgm.components.locomotion import WalkParams

    fast = WalkParams.fast_gait()
    hands = {"right": (0.45, -0.25, 0.05), "left": (0.45, 0.25, 0.05)}

    def max_forward(task, perturb):
        return Runner(task, seed=0, perturbations=perturb, out_dir=str(tmp_path)).task.walker.p.limits.max_forward

    assert max_forward(walk.Walk(hands=hands, load_known=False), ["load=3"]) == fast.carry_max_forward
    assert max_forward(walk.Walk(), ["load=3"]) == fast.carry_max_forward  # known: in its model
    assert max_forward(walk.Walk(load_known=False), ["load=3"]) == fast.limits.max_forward
    assert max_forward(walk.Walk(), []) == fast.limits.max_forward


def test_set_arms_names_only_upper_body_joints(tmp_path):
    walker = Runner(walk.Walk(), seed=0, out_dir=str(tmp_path)).task.walker
    with pytest.raises(KeyError, match="not an arm or torso joint"):
        walker.set_arms({"leftKneePitch": 0.3})
    with pytest.raises(KeyError, match="not an arm or torso joint"):
        walker.set_arms({"leftWrist": 0.3})


def test_the_default_fast_gait_walks_faster_than_the_steady_one_and_unknown_gaits_are_refused(tmp_path):
    """``aihgm run walk`` walks the fast gait (:meth:`WalkParams.fast_gait`) unless ``--gait steady`` (``WalkParams()``):
    the same 2 m walk, to success, in less time; the CLI offers exactly the task's gaits."""
    from aihgm.cli import build_parser

    times = {}
    for gait in (None, "steady"):
        summary = run_task("walk", seed=0, out_dir=str(tmp_path / str(gait)), extra={"target": "2,0", "gait": gait})
        assert summary["success"] and not summary["fell"] and summary["gait"] == (gait or "fast")
        times[gait] = summary["time_to_target_s"]
    assert times[None] < 0.9 * times["steady"]
    with pytest.raises(ValueError, match="gait"):
        run_task("walk", seed=0, out_dir=str(tmp_path / "x"), extra={"target": "2,0", "gait": "sprint"})
    parser = build_parser()
    assert parser.parse_args(["run", "walk"]).gait == walk.DEFAULT_GAIT
    for gait in walk.GAITS:
        assert parser.parse_args(["run", "walk", "--gait", gait]).gait == gait
    with pytest.raises(SystemExit):
        parser.parse_args(["run", "walk", "--gait", "sprint"])


def test_the_cli_carries_an_unmodelled_load_with_the_fast_gait(tmp_path):
    """``aihgm run walk --perturb load=3 --unmodelled-load`` with the palms held ahead: the robot's model lacks the
    3 kg (``payload_known_kg`` 0), it takes its carrying steps and arrives."""
    from aihgm.cli import main

    argv = ["run", "walk", "--gait", "fast", "--target", "2.5,0", "--right", "0.45,-0.25,0.05", "--left",
            "0.45,0.25,0.05", "--perturb", "load=3", "--unmodelled-load", "--seed", "2", "--out", str(tmp_path), "--json"]
    assert main(argv) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["success"] and not summary["fell"] and summary["payload_known_kg"] == 0.0
    assert max(summary["hand_error_m"].values()) < 0.03


def test_a_negative_target_is_a_target_not_an_option(tmp_path):
    from aihgm.cli import build_parser, _join_coordinates

    args = build_parser().parse_args(_join_coordinates(["run", "walk", "--target", "-1.5,2.0", "--left", "-0.1,0.3,0"]))
    assert args.target == "-1.5,2.0" and args.left == "-0.1,0.3,0"


def test_the_declared_sensor_noise_is_what_the_walk_runs_with(tmp_path):
    """``--perturb noise=SIGMA`` reaches the walk (every sensor scaled), and the summary says what the sensors did."""
    summary = run_task("walk", seed=0, duration=0.5, out_dir=str(tmp_path), extra={"target": "1,0"},
                       perturbations=["noise=0.002"])
    assert summary["encoder_noise_rad"] == 0.002 and summary["sensor_noise"]["gyro"] == pytest.approx(0.01)
