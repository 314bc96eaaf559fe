"""Push-recovery envelopes (issue 25): success against impulse, per direction, walking and standing, at random phases.

The seed's pelvis push, F(t) = (4t/T − 4t²/T²)·J/T over T = 0.1 s (impulse 2J/3), from the front, back, left and right,
with impulses of 20 … 100 N·s, at a time drawn uniformly by each trial's seed (``at=random``):
- walking: during a 4 m walk of ``aihgm run walk`` (the fast gait), from the first step's lift to the gait's arrival;
  success as in the walking table: at the target, standing, no fall;
- standing: during 6 s of ``aihgm run stand``, between 0.5 s and 4.5 s; success: no fall.
Seeds 100 … (fresh: the controllers were tuned on seeds 0–39). Writes push_envelope.json (every trial, as it finishes:
an interrupted run loses nothing and a rerun resumes), push_envelope.md (success rate per impulse and direction, the
largest impulse recovered ≥ 90 % of the time, the CoM's Δv = impulse / mass) and push_envelope.png.

    python paper/robustness/push_envelope.py [--modes walking,standing] [--directions front,back,left,right]
        [--impulses 20,30,...] [--seeds 10] [--workers 2]
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

HERE = Path(__file__).resolve().parent
OUT_JSON, OUT_MD, OUT_PNG = HERE / "push_envelope.json", HERE / "push_envelope.md", HERE / "push_envelope.png"
IMPULSES = tuple(range(20, 101, 10))  # N·s
DIRECTIONS = ("front", "back", "left", "right")
MODES = ("walking", "standing")
FIRST_SEED = 100
STAND_DURATION = 6.0  # s
RECOVERED = 0.9  # the envelope: the largest impulse recovered at least this often
MASS_KG = 137.29  # `aihgm model show valkyrie`: Δv = impulse / mass at the CoM


def trial(mode: str, direction: str, impulse: float, seed: int) -> dict:
    """One pushed run keeping nothing on disk: its success and when it fell, the push's time and its measured impulse."""
    from aihgm.robot.runner import Runner
    from aihgm.tasks.stand import Stand

    import walk_table

    push = f"push={1.5 * impulse:g},from={direction},at=random"  # (the impulse parameter J: impulse 2J/3)
    if mode == "walking":
        runner = walk_table.walk_run(seed, [push])
        success, _, fell, _ = walk_table.walk_to(runner)
    else:
        runner = Runner(Stand(), seed=seed, duration=STAND_DURATION, perturbations=[push], out_dir=False)
        while runner.step():
            pass
        fell = runner.episode.fell_at
        success = fell is None
    status = runner.sim.mechanism_status()
    return {"mode": mode, "direction": direction, "impulse_Ns": impulse, "seed": seed, "success": bool(success),
            "fell_at_s": fell, "push_at_s": runner.world.perturbations[0].options["at"],
            "applied_impulse_Ns": round(status["push_applied_impulse_Ns"], 2)}


def envelope(rows: list[dict]) -> dict:
    """Per impulse the success rate, and the largest impulse at and below which every rate is ≥ ``RECOVERED``."""
    rates = {}
    for impulse in sorted({r["impulse_Ns"] for r in rows}):
        at = [r["success"] for r in rows if r["impulse_Ns"] == impulse]
        rates[impulse] = (sum(at), len(at))
    largest = None
    for impulse, (ok, n) in rates.items():
        if ok < RECOVERED * n:
            break
        largest = impulse
    return {"rates": rates, "largest": largest}


def write_outputs(results: dict) -> None:
    rows = list(results.values())
    impulses = sorted({r["impulse_Ns"] for r in rows})
    lines = ["# Push-recovery envelopes (issue 25)", "",
             "Measured with `paper/robustness/push_envelope.py`; every trial is in `push_envelope.json`. The seed's push "
             "profile (0.1 s) at a random time of each trial (`at=random`), fresh seeds from 100. Successes / trials per "
             f"impulse; *envelope*: the largest impulse recovered ≥ {RECOVERED:.0%} of the time (and at every smaller "
             "one). Δv = impulse / 137.3 kg at the CoM; the paper's push (66.7 N·s) is Δv ≈ 0.49 m/s.", "",
             "| mode | pushed from | " + " | ".join(f"{i:g} N·s (Δv {i / MASS_KG:.2f})" for i in impulses) + " | envelope |",
             "|---|---|" + "---|" * (len(impulses) + 1)]
    curves = {}
    for mode in MODES:
        for direction in DIRECTIONS:
            sel = [r for r in rows if r["mode"] == mode and r["direction"] == direction]
            if not sel:
                continue
            env = envelope(sel)
            curves[mode, direction] = env["rates"]
            cells = [f"{env['rates'][i][0]}/{env['rates'][i][1]}" if i in env["rates"] else "–" for i in impulses]
            largest = "below the smallest" if env["largest"] is None else f"{env['largest']:g} N·s"
            lines.append(f"| {mode} | {direction} | " + " | ".join(cells) + f" | {largest} |")
    OUT_MD.write_text("\n".join(lines) + "\n")
    _plot(curves)


def _plot(curves: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    for ax, mode in zip(axes, MODES):
        for direction in DIRECTIONS:
            rates = curves.get((mode, direction))
            if rates:
                x = sorted(rates)
                ax.plot(x, [rates[i][0] / rates[i][1] for i in x], marker="o", label=f"from the {direction}")
        ax.axhline(RECOVERED, color="k", ls=":", lw=1)
        ax.axvline(66.7, color="r", ls="--", lw=1, label="the paper's push")
        ax.set(title=mode, xlabel="impulse (N·s)", ylim=(-0.05, 1.05))
    axes[0].set_ylabel("recovered (fraction of trials)")
    axes[1].legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(OUT_PNG, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--modes", default=",".join(MODES))
    parser.add_argument("--directions", default=",".join(DIRECTIONS))
    parser.add_argument("--impulses", default=",".join(map(str, IMPULSES)), help="N·s, comma-separated")
    parser.add_argument("--seeds", type=int, default=10, help="random push times per point (seeds from 100)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    modes, directions = args.modes.split(","), args.directions.split(",")
    for name, given, known in (("mode", modes, MODES), ("direction", directions, DIRECTIONS)):
        unknown = sorted(set(given) - set(known))
        if unknown:
            parser.error(f"unknown {name} {unknown}; known: {', '.join(known)}")
    impulses = [float(v) for v in args.impulses.split(",")]
    results = json.loads(OUT_JSON.read_text()) if OUT_JSON.exists() else {}
    jobs = [(m, d, i, s) for m in modes for i in impulses for d in directions
            for s in range(FIRST_SEED, FIRST_SEED + args.seeds)]
    todo = [job for job in jobs if "/".join(map(str, job)) not in results]
    from tqdm import tqdm

    with ProcessPoolExecutor(max_workers=args.workers) as pool, tqdm(total=len(todo), desc="pushes", file=sys.stderr) as bar:
        futures = {pool.submit(trial, *job): "/".join(map(str, job)) for job in todo}
        for future in as_completed(futures):
            results[futures[future]] = future.result()
            OUT_JSON.write_text(json.dumps(results, indent=1))  # (after each trial: an interrupted run loses nothing)
            bar.update()
    write_outputs(results)
    print(OUT_MD.read_text())


if __name__ == "__main__":
    main()
