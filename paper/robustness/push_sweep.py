"""The table's push at nine phases of the gait (issue 6): writes push_sweep.json (every walk) and push_sweep.md.

The table pushes (``push=100``, 66.7 N·s) at 3.0 s only, one phase of the gait; here the same push comes at 3.0, 3.1,
… 3.8 s, from behind and from the front, for seeds 0–5 (54 walks of 4 m per side and gait). Success as in the table.
Resumable like walk_table.py.

    python paper/robustness/push_sweep.py [--gait fast|steady] [--side back|front]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import walk_table  # noqa: E402
from aihgm.tasks.walk import GAITS  # noqa: E402

HERE = Path(__file__).resolve().parent
OUT_JSON, OUT_MD = HERE / "push_sweep.json", HERE / "push_sweep.md"
PUSH_TIMES = tuple(round(3.0 + 0.1 * i, 1) for i in range(9))  # s
SEEDS = range(6)
SIDES = ("back", "front")


def trial(gait: str, side: str, at: float, seed: int) -> dict:
    result = walk_table.trial(f"push_{side}", seed, gait, perturb=[f"push=100,from={side},at={at}"])
    return {"gait": gait, "side": side, "push_at_s": at, "seed": seed, "success": result["success"],
            "fell_at_s": result["fell_at_s"]}


def write_md(results: dict) -> None:
    lines = ["# The table's push at nine phases of the gait (issue 6)", "",
             "Measured with `paper/robustness/push_sweep.py`; every walk is in `push_sweep.json`. Successes of "
             f"{len(SEEDS)} seeds at each push time.", "",
             "| gait | pushed from | " + " | ".join(f"{t} s" for t in PUSH_TIMES) + " | all |",
             "|---|---|" + "---|" * (len(PUSH_TIMES) + 1)]
    for gait in GAITS:
        for side in SIDES:
            rows = [r for r in results.values() if r["gait"] == gait and r["side"] == side]
            if not rows:
                continue
            per = [sum(r["success"] for r in rows if r["push_at_s"] == t) for t in PUSH_TIMES]
            lines.append(f"| {gait} | {side} | " + " | ".join(map(str, per)) + f" | {sum(per)}/{len(rows)} |")
    OUT_MD.write_text("\n".join(lines) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--gait", default=None, choices=sorted(GAITS), help="one gait (default: all)")
    parser.add_argument("--side", default=None, choices=SIDES, help="one side (default: both)")
    args = parser.parse_args()
    jobs = [(f"{gait}/{side}/{at}/{seed}", lambda g=gait, s=side, a=at, k=seed: trial(g, s, a, k))
            for gait in GAITS if args.gait in (None, gait) for side in SIDES if args.side in (None, side)
            for at in PUSH_TIMES for seed in SEEDS]
    write_md(walk_table.run_resumable(OUT_JSON, jobs))
    print(OUT_MD.read_text())


if __name__ == "__main__":
    main()
