"""Amputee approach-and-stop measurement: approach.py "targets" "seeds" "overrides" [duration]
e.g. approach.py "[(1,0),(2,0)]" "range(10)" "amputee_approach=True" 40"""
import aihgm, os; assert aihgm.__file__.startswith(os.getcwd()), aihgm.__file__
import sys, time
from dataclasses import replace
import numpy as np
from aihgm.components.locomotion import WalkParams
from aihgm.components.locomotion.footsteps import StepLimits
from aihgm.components.locomotion import gait
from aihgm.tasks.walk import SETTLE_TIME, SUCCESS_RADIUS, WalkRun

targets = eval(sys.argv[1]); seeds = eval(sys.argv[2])
over = sys.argv[3] if len(sys.argv) > 3 else ""
duration = float(sys.argv[4]) if len(sys.argv) > 4 else 40.0
P = eval(f"replace(WalkParams(), {over})", dict(replace=replace, WalkParams=WalkParams, StepLimits=StepLimits, gait=gait, np=np))
FALL_Z, FALL_TILT = 0.8, np.deg2rad(60.0)
rows = []
for tgt in targets:
    for s in seeds:
        t0 = time.time()
        run = WalkRun(s, ["amputate=right"], params=P)
        sim, wk = run.sim, run.walker
        wk.set_target(*tgt)
        arrived = fell = None
        for _ in range(int(duration / sim.dt)):
            run.step()
            if sim.pelvis_position()[2] < FALL_Z or sim.pelvis_tilt() > FALL_TILT:
                fell = sim.time; break
            if wk.arrived:
                arrived = sim.time if arrived is None else arrived
                if sim.time - arrived >= SETTLE_TIME: break
            else:
                arrived = None
        err = float(np.hypot(*(sim.pelvis_position()[:2] - np.array(tgt))))
        ok = fell is None and arrived is not None and err <= SUCCESS_RADIUS
        rows.append((tgt, s, ok, arrived, fell, err))
        print(tgt, s, "OK" if ok else "--", "arr", arrived and round(arrived, 1), "fell", fell and round(fell, 1),
              "err", round(err, 3), "xy", sim.pelvis_position()[:2].round(2), "mode", wk.mode, "rec", wk.recoveries,
              f"{time.time()-t0:.0f}s", flush=True)
for tgt in targets:
    r = [x for x in rows if x[0] == tgt]
    ts = [x[3] for x in r if x[2]]
    print(f"SUMMARY {tgt} {over!r}: arrived {sum(x[2] for x in r)}/{len(r)} falls {sum(x[4] is not None for x in r)} "
          f"mean t {np.mean(ts) if ts else float('nan'):.1f} mean err {np.mean([x[5] for x in r]):.3f}")
