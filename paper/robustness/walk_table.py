"""Robustness counts of the walking controller (issue 6): writes walk_table_GAIT.json (every trial) and .md.

Resumable: each trial's result is written to the JSON as soon as it finishes; a rerun skips finished trials.

    python paper/robustness/walk_table.py [--only GROUP] [--seeds N] [--gait fast|steady]

The gait is that of ``aihgm run walk --gait``: the fast one by default (:meth:`WalkParams.fast_gait`,
walk_table_fast.json / .md), or the steady one (``WalkParams()``, walk_table_steady.json / .md).

Groups: random targets (20 seeds, 1–5 m at any bearing), then walking 4 m under each perturbation (10 seeds):
push from the front / back (push=100 at 3 s), incline 5°, glass 0.3, obstacles, right foot amputated; and partial
autonomy (random pelvis targets re-drawn every 2 s for 60 s, 10 seeds: success = no fall).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from aihgm.robot.runner import Runner  # noqa: E402
from aihgm.tasks.walk import DEFAULT_GAIT, GAITS, SUCCESS_RADIUS, Walk  # noqa: E402

HERE = Path(__file__).resolve().parent


def outputs(gait: str = DEFAULT_GAIT) -> tuple[Path, Path]:
    """The table's JSON (every trial) and Markdown for ``gait``."""
    return HERE / f"walk_table_{gait}.json", HERE / f"walk_table_{gait}.md"


GROUPS = {
    "random_targets": dict(seeds=20, need=19, speed=0.4, perturb=[], label="20 random targets 1–5 m, any bearing"),
    "push_front": dict(seeds=10, need=8, perturb=["push=100,from=front,at=3"], label="push 66.7 N·s from the front"),
    "push_back": dict(seeds=10, need=8, perturb=["push=100,from=back,at=3"], label="push 66.7 N·s from the back"),
    "incline": dict(seeds=10, need=8, perturb=["incline=5"], label="5° incline up and down"),
    "glass": dict(seeds=10, need=8, perturb=["glass=0.3"], label="friction-0.3 plate"),
    "obstacles": dict(seeds=10, need=8, perturb=["obstacles"], label="three 5 kg obstacles"),
    "amputate_right": dict(seeds=10, need=7, perturb=["amputate=right"], label="right foot amputated"),
    "partial_autonomy": dict(seeds=10, need=9, perturb=[], label="random targets at 0.5 Hz for 60 s (no fall)"),
}


def random_target(seed: int) -> tuple[float, float]:
    rng = np.random.default_rng(500 + seed)
    r, bearing = rng.uniform(1.0, 5.0), rng.uniform(-np.pi, np.pi)
    return float(r * np.cos(bearing)), float(r * np.sin(bearing))


def walk_run(seed: int, perturb, gait: str = DEFAULT_GAIT, target=(4.0, 0.0), duration: float | None = None,
             stop_on_arrival: bool = True, lesions=()) -> Runner:
    """A walk of ``aihgm run walk`` (the robot's model through the one runner), keeping nothing on disk."""
    task = Walk(target, gait=gait, stop_on_arrival=stop_on_arrival)
    return Runner(task, seed=seed, duration=duration, perturbations=perturb, lesions=lesions,
                  out_dir=Path(tempfile.gettempdir()) / "aihgm-trial")


def walk_to(runner: Runner) -> tuple[bool, float | None, float | None, float]:
    """Step ``runner`` to its end: (success, arrival time, fall time, final pelvis error).

    Arrived: the walker standing at its target for ``SETTLE_TIME``; success: arrived, no fall, the pelvis within
    ``SUCCESS_RADIUS``; a fall: :func:`aihgm.tasks.episode.fallen`, as in a task run.
    """
    while runner.step():
        pass
    runner.episode.discard()
    task, sim = runner.task, runner.sim
    fell = runner.episode.fell_at
    error = float(np.hypot(*(sim.pelvis_position()[:2] - np.array(task.target))))
    arrived = task.arrived_at
    return fell is None and arrived is not None and error <= SUCCESS_RADIUS, arrived, fell, error


def trial(group: str, seed: int, gait: str = DEFAULT_GAIT, perturb: list[str] | None = None) -> dict:
    """One trial of ``group`` with ``gait``; ``perturb`` replaces the group's perturbations (the push sweep)."""
    spec = GROUPS[group]
    perturb = spec["perturb"] if perturb is None else perturb
    if group == "partial_autonomy":
        rng = np.random.default_rng(900 + seed)
        runner = walk_run(seed, perturb, gait, target=(0.0, 0.0), duration=60.0, stop_on_arrival=False)
        walker = runner.task.walker
        while not runner.done:
            if runner.k % int(2.0 / runner.dt) == 0:  # a new pelvis target every 2 s, about where the robot believes it is
                here = runner.sim.pelvis_position()[:2] if runner.k == 0 else walker.state.pelvis[:2]
                walker.set_target(*(here + rng.uniform(-1.0, 1.0, 2)))
            runner.step()
        runner.episode.discard()
        fell = runner.episode.fell_at
        return {"group": group, "seed": seed, "success": fell is None, "fell_at_s": fell, "steps": walker.steps_taken}
    target = random_target(seed) if group == "random_targets" else (4.0, 0.0)
    distance = float(np.hypot(*target))
    runner = walk_run(seed, perturb, gait, target)
    ok, arrived, fell, error = walk_to(runner)
    return {"group": group, "seed": seed, "target": [round(t, 3) for t in target], "success": ok, "fell_at_s": fell,
            "time_to_target_s": arrived if ok else None, "mean_speed_m_s": round(distance / arrived, 3) if ok else None,
            "final_error_m": round(error, 3), "progress_m": round(float(runner.sim.pelvis_position()[0]), 3),
            "steps": runner.task.walker.steps_taken}


def run_resumable(path: Path, jobs) -> dict:
    """Run every ``(key, trial)`` of ``jobs`` whose key the JSON at ``path`` lacks, writing the JSON after each one
    (an interrupted run loses nothing); returns all the results."""
    results = json.loads(path.read_text()) if path.exists() else {}
    for key, trial_fn in jobs:
        if key not in results:
            results[key] = trial_fn()
            path.write_text(json.dumps(results, indent=1))
            print(key, results[key], flush=True)
    return results


def write_md(results: dict, gait: str = DEFAULT_GAIT) -> None:
    out_json, out_md = outputs(gait)
    command = "walk_table.py" + ("" if gait == DEFAULT_GAIT else f" --gait {gait}")
    lines = [f"# Walking controller: robustness counts (issue 6), {gait} gait", "",
             f"Measured with `paper/robustness/{command}`; every trial is in `{out_json.name}`.", "",
             "| condition | seeds run | successes | target | met | falls | mean speed of successes (m/s) |",
             "|---|---|---|---|---|---|---|"]
    for group, spec in GROUPS.items():
        rows = [r for k, r in results.items() if r["group"] == group]
        ok = sum(r["success"] for r in rows)
        falls = sum(r["fell_at_s"] is not None for r in rows)
        speeds = [r["mean_speed_m_s"] for r in rows if r.get("mean_speed_m_s")]
        need = f"≥ {spec['need']}/{spec['seeds']}" + (f", ≥ {spec['speed']} m/s" if "speed" in spec else "")
        fast = not speeds or np.mean(speeds) >= spec.get("speed", 0.0)
        met = "yes" if len(rows) == spec["seeds"] and ok >= spec["need"] and fast else ("no" if rows else "not run")
        speed = f"{np.mean(speeds):.2f}" if speeds else "–"
        lines.append(f"| {spec['label']} | {len(rows)} | {ok} | {need} | {met} | {falls} | {speed} |")
    lines += ["", "How the controller works, what limits the conditions not met and what was tried: `walk_notes.md`."]
    out_md.write_text("\n".join(lines) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--only", default=None, choices=list(GROUPS))
    parser.add_argument("--seeds", type=int, default=None, help="run only the first N seeds of each group")
    parser.add_argument("--gait", default=DEFAULT_GAIT, choices=sorted(GAITS))
    args = parser.parse_args()
    out_json, out_md = outputs(args.gait)
    jobs = [(f"{group}/{seed}", lambda group=group, seed=seed: trial(group, seed, args.gait))
            for group, spec in GROUPS.items() if not args.only or group == args.only
            for seed in range(spec["seeds"] if args.seeds is None else min(args.seeds, spec["seeds"]))]
    results = run_resumable(out_json, jobs)
    write_md(results, args.gait)
    print(out_md.read_text())


if __name__ == "__main__":
    main()
