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
    assert report["aihgm_bounded_casadi_qpoases"]["max_position_difference_m"] < 1e-6


def test_unknown_bench_and_task_are_named():
    out = subprocess.run([sys.executable, "-m", "aihgm.cli", "bench", "nothing"], capture_output=True, text=True)
    assert out.returncode != 0 and "unknown benchmark 'nothing'" in out.stderr
    out = subprocess.run([sys.executable, "-m", "aihgm.cli", "run", "dance"], capture_output=True, text=True)
    assert out.returncode == 2 and "invalid choice: 'dance'" in out.stderr and "stand" in out.stderr


def test_bench_stand_reports_the_loop_next_to_raw_stepping():
    report, _ = _json_stdout("bench", "stand", "--quick", "--json")
    assert report["raw_mj_step"]["steps_per_s"] > 0 and report["stand_loop"]["real_time_factor"] > 1.0
    ratio = report["stand_loop"]["steps_per_s"] / report["raw_mj_step"]["steps_per_s"]
    assert abs(report["loop_over_raw"] - ratio) < 2e-3
