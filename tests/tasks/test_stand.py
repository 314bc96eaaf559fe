"""The standing run: impedance reflex at 500 Hz holds the nominal pose; amputation runs and reports honestly."""

import json
import subprocess
import sys

import numpy as np
import pytest

from aihgm.tasks import run_task


def test_stand_ten_seconds(tmp_path):
    summary = run_task("stand", seed=0, duration=10.0, out_dir=str(tmp_path))
    assert summary["success"] and not summary["fell"]
    assert summary["min_pelvis_height_m"] >= 1.0
    assert summary["sim_time_s"] == pytest.approx(10.0)
    assert summary["real_time_factor"] > 1.0
    assert json.loads((tmp_path / "summary.json").read_text()) == summary
    assert (tmp_path / "pelvis_height.png").stat().st_size > 1000


def test_same_seed_same_numbers(tmp_path):
    a = run_task("stand", seed=3, duration=1.0, out_dir=str(tmp_path / "a"))
    b = run_task("stand", seed=3, duration=1.0, out_dir=str(tmp_path / "b"))
    assert a["min_pelvis_height_m"] == b["min_pelvis_height_m"]


def test_amputated_robot_falls_on_the_reflex_arc_alone_and_stands_on_the_walkers_balance(tmp_path):
    # Measured: on one foot and a stump the joint level alone (--legs posture) falls within 3 s; the walker's balance
    # (the default legs) keeps it standing 5 s. The summary says which.
    reflex = run_task("stand", seed=0, duration=5.0, perturbations=["amputate=right"], out_dir=str(tmp_path / "a"),
                      extra={"legs": "posture"})
    balanced = run_task("stand", seed=0, duration=5.0, perturbations=["amputate=right"], out_dir=str(tmp_path / "b"))
    assert reflex["joints_actuated"] == 22 and reflex["perturbations"] == [{"name": "amputate", "value": "right"}]
    assert reflex["fell"] and reflex["fell_at_s"] < 3.0 and not reflex["success"] and reflex["legs"] == "posture"
    assert not balanced["fell"] and balanced["success"] and balanced["legs"] == "walker"


@pytest.mark.parametrize("side", ["front", "back"])
def test_a_standing_robot_pushed_steps_and_stands_again(tmp_path, side):
    """The paper's push (66.7 N·s) at a phase where its DCM leaves the feet (seed 103: at 0.80 s): the walker on the
    reflex arc alone falls; the standing capture step catches it in one step, and it stands."""
    push = [f"push=100,from={side},at=random"]
    reflex = run_task("stand", seed=103, duration=5.0, perturbations=push, out_dir=str(tmp_path / "a"), extra={"legs": "posture"})
    stepped = run_task("stand", seed=103, duration=5.0, perturbations=push, out_dir=str(tmp_path / "b"))
    assert reflex["fell"] and reflex["perturbations"][0]["at"] == stepped["perturbations"][0]["at"]
    assert stepped["success"] and stepped["steps"] >= 1


def test_cli_json_is_one_object_on_stdout(tmp_path):
    out = subprocess.run([sys.executable, "-m", "aihgm.cli", "run", "stand", "--duration", "0.5", "--json", "--out", str(tmp_path),
                          "--perturb", "push=20,at=0.1"], capture_output=True, text=True, check=True)
    summary = json.loads(out.stdout)
    for key in ("task", "seed", "success", "fell", "sim_time_s", "wall_time_s", "real_time_factor", "perturbations"):
        assert key in summary
    assert summary["perturbations"] == [{"name": "push", "value": 20.0, "from": "front", "at": 0.1}]


def test_cli_bad_perturbation_is_a_clear_error(tmp_path):
    out = subprocess.run([sys.executable, "-m", "aihgm.cli", "run", "stand", "--perturb", "incline=steep", "--out", str(tmp_path)],
                         capture_output=True, text=True)
    assert out.returncode == 2 and "'steep' is not a number" in out.stderr and out.stdout == ""


def test_video_frame_is_not_blank_and_mp4_is_written(tmp_path):
    import imageio.v2 as imageio

    from aihgm.sim.simulator import Simulator
    from aihgm.sim.video import VideoRecorder
    from aihgm.worlds import build_world

    sim = Simulator(build_world("flat"))
    recorder = VideoRecorder(sim.model, tmp_path / "v.mp4", width=160, height=128)
    frame = recorder.render(sim.data)
    assert frame.shape == (128, 160, 3)
    assert frame.std() > 10 and len(np.unique(frame.reshape(-1, 3), axis=0)) > 50
    centre = frame[40:90, 60:100].astype(float)  # the robot stands in the middle of the picture
    assert np.abs(centre - frame[:10].mean(axis=(0, 1))).mean() > 10
    for _ in range(3):
        recorder.maybe_capture(sim.data)
        sim.data.time += 0.04
    path = recorder.close()
    assert path.stat().st_size > 0 and len(imageio.mimread(path)) == 3
