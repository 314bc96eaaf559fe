"""The CLI contract: every --json output is exactly one JSON object on stdout, whatever C libraries print."""

import json
import subprocess
import sys


def _json_stdout(*args):
    out = subprocess.run([sys.executable, "-m", "aihgm.cli", *args], capture_output=True, text=True, check=True)
    lines = [line for line in out.stdout.splitlines() if line.strip()]
    assert len(lines) == 1, out.stdout[:500]
    return json.loads(lines[0]), out.stderr


def test_bench_mpc_json_survives_the_qpoases_banner():
    report, stderr = _json_stdout("bench", "mpc", "--quick", "--json")
    assert report["aihgm"]["median_ms"] > 0 and report["naive_opti"]["median_ms"] > 0
    assert "Online Active Set" not in stderr and "Copyright" not in stderr  # qpOASES's licence banner is silenced
    assert report["aihgm_bounded_casadi_qpoases"]["max_position_difference_m"] < 1e-6


def test_unknown_bench_and_task_are_named():
    out = subprocess.run([sys.executable, "-m", "aihgm.cli", "bench", "nothing"], capture_output=True, text=True)
    assert out.returncode == 2 and "invalid choice: 'nothing'" in out.stderr
    out = subprocess.run([sys.executable, "-m", "aihgm.cli", "run", "dance"], capture_output=True, text=True)
    assert out.returncode == 2 and "invalid choice: 'dance'" in out.stderr and "stand" in out.stderr


def test_bench_stand_reports_the_loop_next_to_raw_stepping():
    report, _ = _json_stdout("bench", "stand", "--quick", "--json")
    assert report["raw_mj_step"]["steps_per_s"] > 0 and report["stand_loop"]["real_time_factor"] > 1.0
    ratio = report["stand_loop"]["steps_per_s"] / report["raw_mj_step"]["steps_per_s"]
    assert abs(report["loop_over_raw"] - ratio) < 2e-3


def _cli(*args, cwd=None, env=None):
    return subprocess.run([sys.executable, "-m", "aihgm.cli", *args], capture_output=True, text=True, cwd=cwd, env=env)


def test_version_and_the_benchmarks_listed():
    from aihgm import __version__

    assert _cli("--version").stdout.strip() == f"aihgm {__version__}"
    assert "box-door, inference, mpc, stand, walk" in _cli("bench", "--help").stdout


def test_exit_codes_a_fall_is_1_with_its_summary_and_bad_input_is_2_with_nothing_written(tmp_path):
    out = _cli("run", "stand", "--duration", "3", "--perturb", "amputate=right", "--legs", "posture", "--out",
               str(tmp_path / "fell"), "--json")
    assert out.returncode == 1 and json.loads(out.stdout)["fell"] and (tmp_path / "fell" / "summary.json").exists()
    out = _cli("run", "walk", "--target", "1e9,0", "--out", str(tmp_path / "far"))
    assert out.returncode == 2 and "at most 50 m" in out.stderr and not (tmp_path / "far").exists()
    out = _cli("run", "stand", "--duration", "0.2", "--out", "/proc/aihgm-cannot-write")
    assert out.returncode == 2 and "cannot write '/proc/aihgm-cannot-write'" in out.stderr and "Traceback" not in out.stderr
    (tmp_path / "a-file").write_text("")
    out = _cli("run", "stand", "--duration", "0.2", "--out", str(tmp_path / "a-file" / "sub"))
    assert out.returncode == 2 and f"{tmp_path / 'a-file'} is not a folder" in out.stderr and "Traceback" not in out.stderr


def test_video_without_mujoco_gl_set_and_runs_that_do_not_overwrite_each_other(tmp_path):
    import os

    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    out = _cli("run", "stand", "--duration", "0.2", "--video", "stand.mp4", cwd=tmp_path, env=env)
    assert out.returncode == 0, out.stderr
    assert "Warning" not in out.stderr, out.stderr  # (nothing for a user to worry about)
    assert (tmp_path / "stand.mp4").stat().st_size > 0
    import time

    time.sleep(1.1)  # (the default folder is named to the second)
    assert _cli("run", "stand", "--duration", "0.2", cwd=tmp_path).returncode == 0
    assert len(list((tmp_path / "runs").glob("stand-seed0-*"))) == 2


def test_ctrl_c_is_exit_130_with_the_run_so_far_kept_and_marked(tmp_path):
    import signal
    import time

    proc = subprocess.Popen([sys.executable, "-m", "aihgm.cli", "run", "stand", "--duration", "600", "--out", str(tmp_path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # (xdist's workers ignore it)
    time.sleep(8.0)  # imports and set-up, then the run
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "interrupted" in err and "Traceback" not in err
    summary = json.loads((tmp_path / "summary.json").read_text())  # the run so far, kept and marked
    assert summary["interrupted"] and 0 < summary["sim_time_s"] < 600


def test_a_failing_run_leaves_its_output_folder_as_it_was(tmp_path):
    """An unreachable reach fails after set-up: the folder it would have written is not created, and an existing
    one keeps its files."""
    out = _cli("run", "reach", "--right", "3,0,0", "--out", str(tmp_path / "new"))
    assert out.returncode == 2 and not (tmp_path / "new").exists()
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "summary.json").write_text("{}")
    out = _cli("run", "reach", "--right", "3,0,0", "--out", str(tmp_path / "old"))
    assert out.returncode == 2 and (tmp_path / "old" / "summary.json").read_text() == "{}"
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name]  # nothing staged is left behind


def test_a_hand_target_outside_the_arms_workspace_is_refused_before_the_run_with_the_distance(tmp_path):
    for task in ("reach", "walk"):
        out = _cli("run", task, "--right", "0.9,-0.9,0.7", "--out", str(tmp_path / task))
        assert out.returncode == 2 and not (tmp_path / task).exists() and "Traceback" not in out.stderr
        assert "outside the right arm's reachable workspace" in out.stderr and "0.46" in out.stderr
