"""Task 1 (box and door) counts: writes box_door_table.json (every trial, resumable) and box_door_table.md.

    python paper/tasks/box_door_table.py [--only GROUP ...] [--seeds N] [--workers N]

Each trial is ``aihgm run box-door`` through the one runner (the robot's explicit model, its planning level
inverted every 2 s), on seed N (the start pose, the sensor noise and the box's place on table 1 by ±3 cm). Each
finished trial is written to the JSON at once, so an interrupted run loses nothing and a rerun skips what is done.
Groups and their targets are those of the issue: the efe and dqn planners unperturbed; the efe planner under the
seed's perturbations; the random planner for 60 s (success: no fall).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

HERE = Path(__file__).resolve().parent
OUT_JSON, OUT_MD = HERE / "box_door_table.json", HERE / "box_door_table.md"
PUSH_AT = 16.0  # s: the robot is carrying the box toward table 2 then (its grasp ends at 8–9 s)

GROUPS = {
    "efe": dict(planner="efe", perturb=[], need=9, label="efe, unperturbed"),
    "dqn": dict(planner="dqn", perturb=[], need=9, label="dqn, unperturbed"),
    "obstacles": dict(planner="efe", perturb=["obstacles"], need=8, label="efe, three 5 kg obstacles by the door"),
    "push_front": dict(planner="efe", perturb=[f"push=100,from=front,at={PUSH_AT:g}"], need=8,
                       label=f"efe, push 66.7 N·s from the front at {PUSH_AT:g} s (carrying)"),
    "push_back": dict(planner="efe", perturb=[f"push=100,from=back,at={PUSH_AT:g}"], need=8,
                      label=f"efe, push 66.7 N·s from behind at {PUSH_AT:g} s (carrying)"),
    "incline": dict(planner="efe", perturb=["incline=5"], need=8, label="efe, 5° incline"),
    "glass": dict(planner="efe", perturb=["glass=0.3"], need=8, label="efe, friction-0.3 plate before the door"),
    "amputate_right": dict(planner="efe", perturb=["amputate=right"], need=7, label="efe, right foot amputated"),
    "random": dict(planner="random", perturb=[], need=9, duration=60.0, label="random sub-goals, 60 s (no fall)"),
}
SEEDS = 10


def trial(key: str) -> tuple[str, dict]:
    """One trial, ``GROUP/SEED``: the summary's numbers, nothing kept on disk."""
    from aihgm.robot.runner import Runner
    from aihgm.tasks.box_door import BoxDoor

    group, seed = key.split("/")
    spec = GROUPS[group]
    runner = Runner(BoxDoor(spec["planner"]), seed=int(seed), duration=spec.get("duration"), perturbations=spec["perturb"],
                    out_dir=False)
    try:
        summary = runner.run()
    except Exception as error:  # (recorded, and the table goes on)
        return key, {"group": group, "seed": int(seed), "success": False, "error": f"{type(error).__name__}: {error}"}
    success = summary["fell"] is False if group == "random" else summary["success"]
    return key, {"group": group, "seed": int(seed), "success": bool(success), "fell_at_s": summary.get("fell_at_s"),
                 "time_to_complete_s": summary.get("time_to_complete_s"), "events": summary.get("events"),
                 "sim_time_s": summary.get("sim_time_s"), "wall_time_s": summary.get("wall_time_s"),
                 "subgoals": [row["goal"] for row in summary.get("subgoal_timeline", [])]}


def write_md(results: dict) -> None:
    lines = ["# Task 1, box and door: counts", "",
             "Measured with `python paper/tasks/box_door_table.py`; every trial, with its seed, its sub-goals and the "
             "times of its events (ground truth, for the record), is in `box_door_table.json`.", "",
             "| condition | seeds run | successes | target | met | falls | mean time to complete (s) |",
             "|---|---|---|---|---|---|---|"]
    for group, spec in GROUPS.items():
        rows = [r for r in results.values() if r["group"] == group]
        ok = sum(r["success"] for r in rows)
        falls = sum(r.get("fell_at_s") is not None for r in rows)
        times = [r["time_to_complete_s"] for r in rows if r.get("time_to_complete_s")]
        met = ("yes" if ok >= spec["need"] else "no") if len(rows) == SEEDS else ("not run" if not rows else "partial")
        mean = f"{sum(times) / len(times):.1f}" if times else "–"
        lines.append(f"| {spec['label']} | {len(rows)} | {ok} | ≥ {spec['need']}/{SEEDS} | {met} | {falls} | {mean} |")
    OUT_MD.write_text("\n".join(lines) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--only", nargs="*", default=None, choices=list(GROUPS))
    parser.add_argument("--seeds", type=int, default=SEEDS)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    results = json.loads(OUT_JSON.read_text()) if OUT_JSON.exists() else {}
    keys = [f"{g}/{s}" for g in GROUPS if not args.only or g in args.only for s in range(args.seeds)
            if f"{g}/{s}" not in results]
    with multiprocessing.get_context("spawn").Pool(args.workers) as pool:
        for key, row in pool.imap_unordered(trial, keys):
            results[key] = row
            OUT_JSON.write_text(json.dumps(dict(sorted(results.items())), indent=1))
            print(key, "success" if row["success"] else "FAIL", row.get("fell_at_s"), row.get("error", ""), flush=True)
    write_md(results)
    print(OUT_MD.read_text())


if __name__ == "__main__":
    main()
