"""Robot runs through the model: read-outs that mean something, lesions by name, the stability level's fast form."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import jax
import numpy as np
import pytest

from aihgm.messages.hierarchy import rollout
from aihgm.model import ComponentPolicy, HierarchicalModel
from aihgm.robot.lesions import parse
from aihgm.robot.model import STABILITY, valkyrie_hierarchy
from aihgm.robot.runner import Runner
from aihgm.robot.stability import KalmanBelief, LinearGaussianLevel, StabilityBelief
from aihgm.tasks import run_task
from aihgm.tasks.stand import Stand
from aihgm.tasks.walk import Walk


def _records(path):
    with np.load(path / "records.npz") as r:
        return {k: r[k] for k in r.files}


def test_a_no_op_lesion_reproduces_the_intact_run_bit_for_bit(tmp_path):
    for task, extra, seconds in (("stand", {}, 1.0), ("walk", {"target": "1,0"}, 1.5)):
        intact = run_task(task, seed=2, duration=seconds, out_dir=str(tmp_path / task / "a"), extra=extra)
        noop = run_task(task, seed=2, duration=seconds, out_dir=str(tmp_path / task / "b"), extra=extra,
                        lesions=["scale:joint/precision/encoders=1", "scale:joint->stability=1"])
        assert len(noop["lesions"]) == 2 and intact["lesions"] == []
        for key in ("final_pelvis", "min_pelvis_height_m", "free_energy"):
            if key in intact:
                assert intact[key] == noop[key], key
        a, b = _records(tmp_path / task / "a"), _records(tmp_path / task / "b")
        assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("side", ["front", "back"])
def test_the_papers_push_raises_the_stability_levels_free_energy(tmp_path, side):
    """Walking 4 m, the seed's push (J = 100, 66.7 N·s) at 3 s: within 0.5 s the stability level's free energy rises
    above its median by more than 3× as much as the walk's own 95th percentile before the push does (its median is
    a few nats below zero: the ratio to the median itself means nothing). Measured, seeds 0–3: 6–16×."""
    summary = run_task("walk", seed=0, out_dir=str(tmp_path), extra={"target": "4,0"},
                       perturbations=[f"push=100,from={side},at=3"])
    r = _records(tmp_path)
    t, F = r["stability/time"], r["stability/free_energy"]
    peak = summary["free_energy"]["stability"]["peaks"][0]["peak"]
    assert peak == pytest.approx(F[(t >= 3.0) & (t <= 3.5)].max(), abs=1e-3)
    median, before = np.median(F), np.percentile(F[(t > 0.5) & (t < 3.0)], 95)
    assert peak - median >= 3.0 * (before - median) and peak - median >= 3.0 * abs(median)
    assert (tmp_path / "free_energy.png").stat().st_size > 1000
    for key in ("stability/weighted_errors/imu_acceleration", "stability/errors/leg_odometry", "joint/complexity",
                "joint/accuracy/encoders", "joint/weighted_errors/velocity", "planning/free_energy"):
        assert key in r


def _standing_sway(lesions, tmp_path):
    """On the reflex arc alone (``legs="posture"``): with the walker's balance the stability level compensates, and
    the lateral sway grows by 5 % only (measured 0.277 → 0.291 mm)."""
    runner = Runner(Stand(legs="posture"), seed=0, duration=4.0, lesions=[parse(x) for x in lesions], out_dir=str(tmp_path))
    pelvis = runner.sim.model.body("pelvis").id
    com = []
    while runner.step():
        com.append(runner.sim.data.subtree_com[pelvis][:2].copy())  # (ground truth: the measurement)
    com = np.array(com)[len(com) // 3:]
    return com.std(axis=0), runner.readouts()["joint"]["free_energy"].mean()


def test_proprioceptive_precision_100x_lower_changes_the_joint_levels_free_energy_and_the_sway(tmp_path):
    sway, F = _standing_sway([], tmp_path / "a")
    sway_lesioned, F_lesioned = _standing_sway(["scale:joint/precision/encoders=0.01"], tmp_path / "b")
    assert abs(F_lesioned - F) > 0.1 * abs(F)
    assert sway_lesioned[1] > 1.2 * sway[1]  # lateral CoM sway (measured: 0.13 → 0.20 mm)


def test_cutting_the_ascending_joint_message_makes_a_walking_robot_fall(tmp_path):
    """In-silico deafferentation: the stability level gets no joint state (its kinematics see a zero pose)."""
    summary = run_task("walk", seed=0, out_dir=str(tmp_path), extra={"target": "2,0"}, lesions=["cut:joint->stability"])
    assert summary["fell"] and summary["fell_at_s"] < 3.0
    assert summary["lesions"][0]["path"] == "joint->stability"


def _roll_rate_rms(lesions, tmp_path):
    runner = Runner(Walk((2.0, 0.0)), seed=0, duration=3.0, lesions=[parse(x) for x in lesions], out_dir=str(tmp_path))
    rate = []
    while runner.step():
        if runner.sim.time > 0.5:
            rate.append(runner.sim.data.qvel[3])  # the pelvis' roll rate (ground truth: the measurement)
    return float(np.sqrt(np.mean((np.array(rate) - np.mean(rate)) ** 2)))


def test_a_40ms_descending_delay_makes_the_walk_oscillate(tmp_path):
    """A 40 ms conduction delay on stability → joint: the pelvis rocks (measured: roll-rate RMS 0.14 → 0.25 rad/s)."""
    assert _roll_rate_rms(["delay:stability->joint=0.04"], tmp_path / "b") > 1.3 * _roll_rate_rms([], tmp_path / "a")


@pytest.mark.parametrize("lesion, message", [
    ("scale:joint/precision/nothing=2", "unknown path 'joint/precision/nothing'"),
    ("scale:joint/precision/encoders=-1", "must be a factor >= 0"),
    ("scale:joint/precision/encoders", "needs =VALUE"),
    ("delay:joint/precision/encoders=0.1", "delay does not apply"),
    ("grow:joint->stability=2", "KIND one of"),
])
def test_a_bad_lesion_is_a_one_line_error_with_exit_2_and_nothing_written(tmp_path, lesion, message):
    out = subprocess.run([sys.executable, "-m", "aihgm.cli", "run", "stand", "--duration", "0.2", "--lesion", lesion,
                          "--out", str(tmp_path / "run")], capture_output=True, text=True)
    assert out.returncode == 2 and message in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert out.stdout == "" and not (tmp_path / "run").exists()


def test_model_show_and_paths_of_the_hierarchy(tmp_path):
    show = subprocess.run([sys.executable, "-m", "aihgm.cli", "model", "show", "valkyrie-hierarchy", "--json",
                           "--diagram", str(tmp_path / "d.png")], capture_output=True, text=True, check=True)
    summary = json.loads(show.stdout)
    assert [lv["name"] for lv in summary["levels"]] == ["planning", "stability", "joint"]
    assert [lv["rate_hz"] for lv in summary["levels"]] == [0.5, 25.0, 500.0]
    assert summary["levels"][1]["components"]["legs"]["host"] == "legs"
    assert (tmp_path / "d.png").stat().st_size > 1000
    paths = json.loads(subprocess.run([sys.executable, "-m", "aihgm.cli", "model", "paths", "valkyrie-hierarchy",
                                       "--json"], capture_output=True, text=True, check=True).stdout)["paths"]
    by_path = {p["path"]: p for p in paths}
    assert by_path["joint/precision/encoders"]["default"] == pytest.approx(1e6)
    assert "delay" in by_path["stability->joint"]["lesions"] and "cut" in by_path["joint->stability"]["lesions"]


def test_the_stability_levels_fast_form_equals_the_jax_kalman_level():
    """The host Kalman filter of the stability level against the JAX level (its policies replaced by a stub that
    the applied ZMP plan overrides: the efference copy), on a synthetic pendulum walk."""
    model = valkyrie_hierarchy()
    lv = model.level(STABILITY)
    na = lv.action_factors["legs"].dim
    stub = {a: ComponentPolicy(lambda belief, context, d=lv.action_factors[a].dim: jax.numpy.zeros(d), 1.0)
            for a in lv.action_factors}
    alone = HierarchicalModel([dataclasses.replace(lv, period=1, policies=stub,
                                                    sees=[m for m in lv.sees if m.name != "joint_state"])])
    rng = np.random.default_rng(0)
    T = 60
    t = 0.04 * np.arange(T)
    com = np.stack([0.3 * t, 0.05 * np.sin(2.5 * t), 0.3 + 0 * t, 0.125 * np.cos(2.5 * t)], axis=1)
    odometry = com + rng.normal(0, [0.002, 0.002, 0.02, 0.02], (T, 4))
    acceleration = rng.normal(0, 0.5, (T, 2))
    zmp = np.stack([0.3 * t, 0.1 * np.sign(np.sin(2.5 * t))], axis=1)
    legs = np.zeros((T, na))
    legs[:, -2:] = zmp
    fast = KalmanBelief(LinearGaussianLevel.of(model, STABILITY, StabilityBelief.MODALITIES), StabilityBelief.MODALITIES)
    means = []
    for k in range(T):
        fast.update({"legs": legs[k - 1]} if k else {}, np.concatenate([odometry[k], acceleration[k]]))
        means.append(fast.mean.copy())
    from aihgm.messages import LevelOptions
    from aihgm.messages.level_gaussian import GaussianLevel

    reads = fast.readouts(GaussianLevel(alone, 0, LevelOptions()))  # the JAX level's read-outs on this filter's moments
    energies = reads["free_energy"]
    obs = {STABILITY: {"leg_odometry": odometry.astype(np.float32), "imu_acceleration": acceleration.astype(np.float32),
                       "legs": legs.astype(np.float32), "arms": np.zeros((T, 8), np.float32)}}
    _, records = rollout(alone, obs, jax.random.PRNGKey(0))
    # from the third tick: on the first two the JAX form's float32 posterior covariance, a vague prior's 100 m² less
    # nearly as much, loses its digits (1e-5 m in the mean, 3.5 nats of free energy at tick 0); this form is float64
    np.testing.assert_allclose(np.array(means)[2:], np.asarray(records[STABILITY]["posterior"]["mean"])[2:], atol=1e-5)
    np.testing.assert_allclose(energies[2:], np.asarray(records[STABILITY]["free_energy"])[2:], rtol=1e-4, atol=1e-3)
    for m in StabilityBelief.MODALITIES:
        np.testing.assert_allclose(reads[f"errors/{m}"][3:], np.asarray(records[STABILITY]["errors"][m])[3:], atol=1e-4)


def test_a_push_at_random_is_drawn_during_the_walk_from_the_runs_seed_and_declared():
    from aihgm.robot.runner import Runner
    from aihgm.tasks.walk import Walk
    from aihgm.worlds.mechanisms import PelvisPush

    def drawn(seed):
        runner = Runner(Walk((4.0, 0.0)), seed=seed, perturbations=["push=100,from=left,at=random"], out_dir=False)
        declared = runner.world.perturbations[0].options
        push = next(m for m in runner.world.mechanisms if isinstance(m, PelvisPush))
        assert push.start_time == declared["at"]  # the push happens when the declaration says
        return declared["at"], declared["drawn_from_s"]

    times = [drawn(seed) for seed in (0, 0, 1, 2, 3)]
    (first, window), (again, _) = times[:2]
    assert first == again and len({t for t, _ in times}) == 4  # the seed decides, and seeds differ
    start, end = window
    assert start == 1.0 and 8.0 < end < 8.2  # from the first step's lift to the fast gait's arrival at 4 m
    assert all(start <= t <= end for t, _ in times)
    with pytest.raises(ValueError, match="at=-1 must be a time >= 0 s, or random"):
        Runner(Walk((4.0, 0.0)), perturbations=["push=100,at=-1"], out_dir=False)
