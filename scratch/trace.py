import sys
from dataclasses import replace
import numpy as np
from aihgm.components.locomotion import WalkParams
from aihgm.components.locomotion.footsteps import StepLimits
from aihgm.tasks.walk import WalkRun
tgt = eval(sys.argv[1]); seed = int(sys.argv[2]); over = sys.argv[3]; dur = float(sys.argv[4])
P = eval(f"replace(WalkParams(), {over})", dict(replace=replace, WalkParams=WalkParams, StepLimits=StepLimits, np=np))
run = WalkRun(seed, ["amputate=right"], params=P); sim, wk = run.sim, run.walker
wk.set_target(*tgt); n = -1; mode = None; rec = 0; rec0 = 0
for _ in range(int(dur / sim.dt)):
    run.step()
    if wk.steps_taken != n or wk.mode != mode or wk.recoveries != rec:
        n, mode, rec = wk.steps_taken, wk.mode, wk.recoveries
        st = wk.steps[0] if wk.steps else None
        print(f"t {sim.time:5.2f} n {n} {mode} rec {rec} true {sim.pelvis_position()[:2].round(2)} mid {wk._midpoint().round(2)} "
              f"L {wk.feet['left'][:2].round(2)} R {wk.feet['right'][:2].round(2)} yawL {wk.feet['left'][3]:.2f} yawR {wk.feet['right'][3]:.2f} ay {wk._approach_yaw} next {st.side if st else None} "
              f"{st.end[:2].round(2) if st else ''} nsteps {len(wk.steps)} fin {wk.final_planned}")
    if wk.recoveries != rec0: rec0 = wk.recoveries; print("  REC", wk.last_recovery)
    if sim.pelvis_position()[2] < 0.8: print("FELL", sim.time); break
