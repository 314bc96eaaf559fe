"""Robustness counts of the walking controller (issue 6): writes walk_table.json (every trial) and walk_table.md.

Resumable: each trial's result is written to the JSON as soon as it finishes; a rerun skips finished trials.

    python paper/robustness/walk_table.py [--only GROUP] [--seeds N]

Groups: random targets (20 seeds, 1–5 m at any bearing), then walking 4 m under each perturbation (10 seeds):
push from the front / back (push=100 at 3 s), incline 5°, glass 0.3, obstacles, right foot amputated; and partial
autonomy (random pelvis targets re-drawn every 2 s for 60 s, 10 seeds: success = no fall).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from aihgm.tasks.walk import SETTLE_TIME, SUCCESS_RADIUS, WalkRun  # noqa: E402

HERE = Path(__file__).resolve().parent
OUT_JSON, OUT_MD = HERE / "walk_table.json", HERE / "walk_table.md"
FALL_Z, FALL_TILT = 0.8, np.deg2rad(60.0)

GROUPS = {
    "random_targets": dict(seeds=20, need=19, perturb=[], label="20 random targets 1–5 m, any bearing"),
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


def trial(group: str, seed: int) -> dict:
    spec = GROUPS[group]
    run = WalkRun(seed, spec["perturb"])
    sim, walker = run.sim, run.walker
    if group == "partial_autonomy":
        rng = np.random.default_rng(900 + seed)
        duration, fell = 60.0, None
        for k in range(int(duration / sim.dt)):
            if k % int(2.0 / sim.dt) == 0:
                here = sim.pelvis_position()[:2] if k == 0 else walker.state.pelvis[:2]
                walker.set_target(*(here + rng.uniform(-1.0, 1.0, 2)))
            run.step()
            if sim.pelvis_position()[2] < FALL_Z or sim.pelvis_tilt() > FALL_TILT:
                fell = sim.time
                break
        return {"group": group, "seed": seed, "success": fell is None, "fell_at_s": fell, "steps": walker.steps_taken}
    target = random_target(seed) if group == "random_targets" else (4.0, 0.0)
    distance = float(np.hypot(*target))
    duration = 10.0 + 3.0 * distance
    walker.set_target(*target)
    arrived, fell = None, None
    for _ in range(int(duration / sim.dt)):
        run.step()
        if sim.pelvis_position()[2] < FALL_Z or sim.pelvis_tilt() > FALL_TILT:
            fell = sim.time
            break
        if walker.arrived:
            arrived = sim.time if arrived is None else arrived
            if sim.time - arrived >= SETTLE_TIME:
                break
        else:
            arrived = None
    error = float(np.hypot(*(sim.pelvis_position()[:2] - np.array(target))))
    ok = fell is None and arrived is not None and error <= SUCCESS_RADIUS
    return {"group": group, "seed": seed, "target": [round(t, 3) for t in target], "success": ok, "fell_at_s": fell,
            "time_to_target_s": arrived if ok else None, "mean_speed_m_s": round(distance / arrived, 3) if ok else None,
            "final_error_m": round(error, 3), "progress_m": round(float(sim.pelvis_position()[0]), 3),
            "steps": walker.steps_taken}


def load() -> dict:
    return json.loads(OUT_JSON.read_text()) if OUT_JSON.exists() else {}


def write_md(results: dict) -> None:
    lines = ["# Walking controller: robustness counts (issue 6)", "",
             "Measured with `paper/robustness/walk_table.py`; every trial is in `walk_table.json`.", "",
             "| condition | seeds run | successes | target | met | mean speed of successes (m/s) |", "|---|---|---|---|---|---|"]
    for group, spec in GROUPS.items():
        rows = [r for k, r in results.items() if r["group"] == group]
        ok = sum(r["success"] for r in rows)
        speeds = [r["mean_speed_m_s"] for r in rows if r.get("mean_speed_m_s")]
        need = f"≥ {spec['need']}/{spec['seeds']}"
        met = "yes" if len(rows) == spec["seeds"] and ok >= spec["need"] else ("no" if rows else "not run")
        lines.append(f"| {spec['label']} | {len(rows)} | {ok} | {need} | {met} | {np.mean(speeds):.2f} |" if speeds else
                     f"| {spec['label']} | {len(rows)} | {ok} | {need} | {met} | – |")
    lines += ["", "Controller: ZMP preview control (cart-table, 1.6 s preview) + whole-body IK on the real CoM, swing leg solved",
              "from the estimated pelvis with raised swing-leg damping and an inertial feedforward M q̈ for the planned sole",
              "acceleration, footholds re-anchored on leg odometry at each touchdown (a foot F/T contact in the last 10 % of",
              "a swing ends the step), DCM feedback 0.5 (clipped at 3 cm) on the commanded CoM; 0.70 s single / 0.15 s",
              "double support, steps ≤ 0.30 m, turning ≤ 0.40 rad out / 0.20 rad in per step. Push recovery: when the",
              "low-passed DCM error (estimate − preview reference) exceeds 7.5 cm the CoM reference restarts from the",
              "estimate and the swing (or next) foot is re-aimed at u = ξ(T) − b, ξ(T) the DCM predicted at its touchdown",
              "(T ≤ 0.25 s), b the nominal DCM offset, clipped to 0.55 m forward / 0.40 m back / 0.17–0.45 m wide; two",
              "more steps follow with 0.6 s single support. A swing foot whose F/T feels > 400 N horizontally mid-swing",
              "(it ran into a box) lands where it is within 0.3 s and the steps are re-planned (normal swings read ≤ 190 N).",
              "Amputee: the Pinocchio model drops the foot's mass (2.27 kg) and takes the shank sphere's lowest point",
              "(0.055 m below the ankle-pitch joint) as a point contact, rolling with the shank; its load is inferred as",
              "m g − F_foot (no F/T), its touchdown gated by its kinematic height; IK places it by position only (hip roll,",
              "hip pitch, knee); the ZMP sits on it in its stance (0.35 s single support), standing it carries 20 % of the",
              "weight; 0.10 m steps, 0.36 m wide, 0.8 s foot stance, 0.6 s double support, capture stepping at 2.5 cm DCM error.",
              "",
              "What limits the rest: the amputee stands on foot + stump (tested for 6 s) and takes 3–12 steps, but on the",
              "point contact the CoM drifts (no ankle moment) and the capture steps chase it, mostly toward the stump side:",
              "it falls after 3–8 s (0/10). The friction-0.3 plate is a 5 cm slab sunk to stand 2 mm proud of the floor:",
              "as a free-standing 2 mm (or 6 mm) box it wedged a sole straddling its edge (F/T −0.7 to −1.8 kN, a MuJoCo",
              "contact artefact of thin boxes), which is why the world changed; on the slab the walker crosses 9/10.",
              "On the ramp (`adopt_terrain`, off by default) the CoM lags its reference by 3–5 cm once on the slope and falls",
              "backward. A CoM lean up the adopted slope (`slope_lean`, low-passed, also added to the DCM reference; off by",
              "default) takes 3–4/10 over the crest (0.3–0.6 m per unit rise/run) but they run away down the far side, and",
              "4–5/10 still fall at the ramp's foot with a sole straddling its edge: 0/10 in every setting tried (0.3–1.2 up,",
              "0–0.6 down); a re-aimed step on a slope now lands on the stance foot's ground plane (it had kept the old",
              "foothold's height and landed in the air stepping back down). Push from behind: 4/10 still trail the DCM after",
              "the first catch step; 0.5 s quick single support gave 7/10 but cost obstacles (5/10), glass (7/10) and",
              "partial autonomy (8/10), and applied only after large forward pushes (`recover_push_ss_time`, off) 4/10;",
              "3 quick steps, 0.65 m reach, 0.2 s to touchdown or resetting at every re-aim did not help. Diagnosed: the catch",
              "step's landing impact makes the kinematic CoM velocity spike (1.16 m/s estimated, 0.6 true), faking a second",
              "push that re-aims the next step forward, then back; no step adjustment in the tick after a contact onset",
              "(`recover_blank=1`) and no second re-aim of a swing landing within 0.25 s (`recover_again_time=0.25`) give 8/10",
              "from behind and 10/10 from the front (seeds 0–29: 21/30 and 28/30, against 13/30 and 24/30) with obstacles,",
              "glass and partial autonomy as before or better, but random-target seed 4 then stands 0.4 s after its time",
              "limit (19/20), so both stay off. The re-aimed swing (0.7 m in 0.25 s) asks about twice the hip's torque: it",
              "lags, then overshoots its foothold by 0.1–0.25 m or strikes the floor with its toe; an acceleration-limited",
              "swing lands on its foothold but over-brakes (the real DCM diverges slower than the LIPM's about the sole centre).",
              "Mean speed stays ≈ 0.25 m/s (0.6 s/0.1 s timing or 0.36 m steps made the flat walk fall)."]
    OUT_MD.write_text("\n".join(lines) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--only", default=None, choices=list(GROUPS))
    parser.add_argument("--seeds", type=int, default=None, help="run only the first N seeds of each group")
    args = parser.parse_args()
    results = load()
    for group, spec in GROUPS.items():
        if args.only and group != args.only:
            continue
        for seed in range(spec["seeds"] if args.seeds is None else min(args.seeds, spec["seeds"])):
            key = f"{group}/{seed}"
            if key in results:
                continue
            results[key] = trial(group, seed)
            OUT_JSON.write_text(json.dumps(results, indent=1))
            print(key, results[key], flush=True)
    write_md(results)
    print(OUT_MD.read_text())


if __name__ == "__main__":
    main()
