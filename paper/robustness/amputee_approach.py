"""The amputee's approach and stop (issue 6): walk to a target with the right foot amputated and stand there.

Not a table condition (the table gives every 4 m walk 22 s); this measures whether the amputee can walk up to a
target and stop at all: six targets, seeds 0–9, 40 s each. Writes amputee_approach.json (every trial, resumable)
and amputee_approach.md.

    python paper/robustness/amputee_approach.py [--seeds N]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from walk_table import run_resumable, walk_run, walk_to  # noqa: E402

HERE = Path(__file__).resolve().parent
OUT_JSON, OUT_MD = HERE / "amputee_approach.json", HERE / "amputee_approach.md"
TARGETS = [(1.0, 0.0), (2.0, 0.0), (4.0, 0.0), (2.0, 0.5), (2.0, -0.5), (3.0, 1.0)]
DURATION = 40.0


def trial(target, seed: int) -> dict:
    ok, arrived, fell, error = walk_to(walk_run(seed, ["amputate=right"], "steady", target, DURATION))
    return {"target": list(target), "seed": seed, "success": ok, "arrived_s": arrived if ok else None,
            "fell_at_s": fell, "final_error_m": round(error, 3)}


def write_md(results: dict) -> None:
    lines = ["# Amputee approach and stop (right foot amputated, 40 s per walk)", "",
             "Measured with `paper/robustness/amputee_approach.py`; every trial is in `amputee_approach.json`.", "",
             "| target (m) | seeds | arrived and standing | falls | mean time to arrive (s) | mean final pelvis error (m) |",
             "|---|---|---|---|---|---|"]
    for target in TARGETS:
        rows = [r for r in results.values() if tuple(r["target"]) == target]
        if not rows:
            continue
        times = [r["arrived_s"] for r in rows if r["success"]]
        falls = sum(r["fell_at_s"] is not None for r in rows)
        mean_time = f"{np.mean(times):.1f}" if times else "–"
        error = np.mean([r["final_error_m"] for r in rows])
        lines.append(f"| ({target[0]:g}, {target[1]:g}) | {len(rows)} | {len(times)} | {falls} | {mean_time} | {error:.3f} |")
    OUT_MD.write_text("\n".join(lines) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args()
    jobs = [(f"{x:g},{y:g}/{seed}", lambda target=(x, y), seed=seed: trial(target, seed))
            for x, y in TARGETS for seed in range(args.seeds)]
    results = run_resumable(OUT_JSON, jobs)
    write_md(results)
    print(OUT_MD.read_text())


if __name__ == "__main__":
    main()
