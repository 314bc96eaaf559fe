import sys
from dataclasses import replace
from pathlib import Path
import numpy as np
sys.path.insert(0, str(Path.cwd() / "paper" / "robustness"))
from walk_table import random_target, walk_to
import aihgm.tasks.walk as walkmod
from aihgm.components.locomotion import WalkParams, gait
from aihgm.components.locomotion.footsteps import StepLimits, wrap
P = WalkParams()
params = replace(P, **eval(sys.argv[2], dict(P=P, gait=gait, StepLimits=StepLimits, replace=replace)))
tot = {}
for s in eval(sys.argv[1]):
    run = walkmod.WalkRun(s, params=params); w = run.walker
    tgt = random_target(s); log = []; rec = [0]
    o = w._touchdown
    def td(step, replan=True, _o=o):
        log.append((w.time, float(np.hypot(*(step.end[:2]-step.start[:2]))), abs(wrap(step.end[3]-step.start[3]))))
        return _o(step, replan)
    w._touchdown = td
    orr = w._recover
    def rc(*a, _o=orr, **k):
        rec[0] += 1; return _o(*a, **k)
    w._recover = rc
    ok, arr, fell, err = walk_to(run, tgt, 40)
    t0 = 0.0; cat = dict(start=0, turn=0, straight=0, short=0, end=0, nturn=0, nstr=0)
    prev = None
    for i, (t, tr, tu) in enumerate(log):
        dt = t - (prev if prev is not None else t)
        if prev is None:
            cat['start'] = t  # includes first step
        elif tu > 0.15: cat['turn'] += dt; cat['nturn'] += 1
        elif tr > 0.25: cat['straight'] += dt; cat['nstr'] += 1
        else: cat['short'] += dt
        prev = t
    cat['end'] = (arr or w.time) - (prev or 0)
    cat['catch'] = rec[0]
    for k, v in cat.items(): tot[k] = tot.get(k, 0) + v
    print(s, f"d {np.hypot(*tgt):.2f} brg {np.degrees(np.arctan2(tgt[1],tgt[0])):5.0f} ok {ok} arr {arr}", {k: round(v, 2) for k, v in cat.items()}, flush=True)
n = len(list(eval(sys.argv[1])))
print("MEAN", {k: round(v / n, 2) for k, v in tot.items()})
