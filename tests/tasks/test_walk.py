"""A short walking run through the task module: it steps forward, its estimate follows the truth, and it reports."""

import json

import numpy as np
import pytest

from aihgm.tasks import walk


def test_short_walk_reaches_its_target_and_reports(tmp_path):
    """A real walk: 1.5 m straight ahead, to success (pelvis within 0.25 m, standing), no fall, in under a minute."""
    summary = walk.run(seed=0, out_dir=str(tmp_path), extra={"target": "1.5,0"})
    assert summary["success"] and not summary["fell"]
    assert summary["final_error_m"] < 0.15
    assert summary["steps"] >= 4
    assert summary["blocked_swings"] == 0  # no normal swing is taken for one blocked by an obstacle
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
    with pytest.raises(ValueError):
        walk.parse_target("1;2")


def test_push_from_the_front_while_walking_is_caught_by_stepping(tmp_path):
    """The paper's push (J = 100, 66.7 N·s) from the front at 3 s while walking 4 m: the capture-point step
    adjustment re-aims the swing foot, the robot stays up and still reaches its target."""
    summary = walk.run(seed=0, out_dir=str(tmp_path), extra={"target": "4,0"}, perturbations=["push=100,from=front,at=3"])
    assert not summary["fell"] and summary["success"]


def test_a_swing_foot_pushed_sideways_mid_swing_lands_where_it_is():
    """A horizontal F/T push above ``swing_block_force`` on the swinging foot (it hit an obstacle) ends the swing
    where the foot is, ``swing_block_land_time`` later, and the steps after it are re-planned; normal swings never
    trigger it on a flat walk."""
    from dataclasses import replace

    from aihgm.components.locomotion import gait

    run = walk.WalkRun(seed=0)
    w = run.walker
    w.set_target(2.0, 0.0)
    while not (w.steps and w.steps[0].t_lift + 0.3 < w.time < w.steps[0].t_land - 0.2 and w._released is w.steps[0]):
        run.step()
        assert run.sim.time < 5.0
    while run.k % run.ticks:
        run.step()
    assert w.blocked_swings == 0
    step = w.steps[0]
    prop = run.sim.sense()
    forces = dict(prop.foot_force)
    forces[step.side] = np.array([-600.0, 0.0, -10.0])
    t_next = w.time + w.p.period
    here = gait.swing_pose(step, w.time, w.p.timing.swing_height, w.p.timing.lift_fraction)
    w.update(replace(prop, foot_force=forces))
    assert w.blocked_swings == 1
    new = w.steps[0]
    assert new.side == step.side
    np.testing.assert_allclose(new.end[:2], here[:2], atol=1e-9)
    assert abs(new.t_land - (t_next - w.p.period + w.p.swing_block_land_time)) < 1e-9
    assert np.linalg.norm(new.end[:2] - step.end[:2]) > 0.02


@pytest.mark.parametrize("kg, known", [(5.0, True), (3.0, False)])
def test_walks_carrying_a_load_with_the_arms_reaching_forward(tmp_path, kg, known):
    """The arm component (min-jerk MPC + IK) holds both palms 0.45 m in front of the pelvis while the walker goes
    2.5 m with a load in the hands: 5 kg the walker's model knows of, or 3 kg it does not (feedback alone)."""
    hands = {"right": (0.45, -0.25, 0.05), "left": (0.45, 0.25, 0.05)}
    run = walk.WalkRun(seed=1, perturbations=[f"load={kg}"], hands=hands, payload_kg=None if known else 0.0)
    assert run.walker.kin.mass == pytest.approx(run.sim.model.body_subtreemass[1] - (0.0 if known else kg))
    run.walker.set_target(2.5, 0.0)
    for _ in range(int(11.0 / run.sim.dt)):
        run.step()
        assert run.sim.pelvis_position()[2] > 0.8
    assert run.walker.arrived and np.hypot(*(run.sim.pelvis_position()[:2] - (2.5, 0.0))) < walk.SUCCESS_RADIUS
    assert max(run.hand_errors().values()) < 0.03


def test_a_run_with_a_load_in_the_hands_tells_the_walker_it_carries_whether_its_mass_is_modelled_or_not():
    from aihgm.components.locomotion import WalkParams

    fast = WalkParams.fast_gait()
    for payload_kg in (None, 0.0):  # the load's mass in the walker's model, or not
        run = walk.WalkRun(seed=0, perturbations=["load=3"], params=fast, payload_kg=payload_kg)
        assert run.walker.p.limits.max_forward == fast.carry_max_forward
    assert walk.WalkRun(seed=0, params=fast).walker.p.limits.max_forward == fast.limits.max_forward


def test_set_arms_names_only_upper_body_joints():
    run = walk.WalkRun(seed=0)
    with pytest.raises(KeyError, match="not an arm or torso joint"):
        run.walker.set_arms({"leftKneePitch": 0.3})
    with pytest.raises(KeyError, match="not an arm or torso joint"):
        run.walker.set_arms({"leftWrist": 0.3})


def test_the_default_fast_gait_walks_faster_than_the_steady_one_and_unknown_gaits_are_refused(tmp_path):
    """``aihgm run walk`` walks the fast gait (:meth:`WalkParams.fast_gait`) unless ``--gait steady`` (``WalkParams()``):
    the same 2 m walk, to success, in less time; the CLI offers exactly the task's gaits."""
    from aihgm.cli import build_parser

    times = {}
    for gait in (None, "steady"):
        summary = walk.run(seed=0, out_dir=str(tmp_path / str(gait)), extra={"target": "2,0", "gait": gait})
        assert summary["success"] and not summary["fell"] and summary["gait"] == (gait or "fast")
        times[gait] = summary["time_to_target_s"]
    assert times[None] < 0.9 * times["steady"]
    with pytest.raises(ValueError, match="gait"):
        walk.run(seed=0, out_dir=str(tmp_path / "x"), extra={"target": "2,0", "gait": "sprint"})
    parser = build_parser()
    assert parser.parse_args(["run", "walk"]).gait == walk.DEFAULT_GAIT
    for gait in walk.GAITS:
        assert parser.parse_args(["run", "walk", "--gait", gait]).gait == gait
    with pytest.raises(SystemExit):
        parser.parse_args(["run", "walk", "--gait", "sprint"])


def test_the_cli_carries_an_unmodelled_load_with_the_fast_gait(tmp_path):
    """``aihgm run walk --gait fast --perturb load=3 --unmodelled-load`` with the palms held ahead: the walker's model
    lacks the 3 kg (``payload_known_kg`` 0), it takes its carrying steps and arrives."""
    from aihgm.cli import main

    argv = ["run", "walk", "--gait", "fast", "--target", "2.5,0", "--right", "0.45,-0.25,0.05", "--left",
            "0.45,0.25,0.05", "--perturb", "load=3", "--unmodelled-load", "--seed", "2", "--out", str(tmp_path), "--json"]
    assert main(argv) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["success"] and not summary["fell"] and summary["payload_known_kg"] == 0.0
    assert max(summary["hand_error_m"].values()) < 0.03
