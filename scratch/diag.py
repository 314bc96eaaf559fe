"""Offline diagnosis of turning falls (truth allowed). usage: diag.py SEEDS OVERRIDES"""
import sys
from dataclasses import replace
from pathlib import Path
import numpy as np
sys.path.insert(0, str(Path.cwd() / "paper" / "robustness"))
import walk_table
from walk_table import random_target, walk_to
import aihgm.tasks.walk as walkmod
from aihgm.components.locomotion import WalkParams, gait
from aihgm.components.locomotion.footsteps import StepLimits, wrap
import mujoco
P = WalkParams()
over = eval(sys.argv[2], dict(P=P, gait=gait, StepLimits=StepLimits, replace=replace))
params = replace(P, **over)
PA = len(sys.argv) > 3
for seed in eval(sys.argv[1]):
    run = walkmod.WalkRun(seed, params=params)
    sim, w = run.sim, run.walker
    m, d = sim.model, sim.data
    jn = sim.joints
    lim = {n: m.jnt_range[m.joint(n).id] for n in jn}
    # foot bodies
    def root_side(b):
        names = []
        while b > 0:
            names.append(m.body(b).name); b = m.body_parentid[b]
        for n in names:
            if n.startswith("left") and ("Ankle" in n or "Foot" in n or "Knee" in n or "Hip" in n): return "L"
            if n.startswith("right") and ("Ankle" in n or "Foot" in n or "Knee" in n or "Hip" in n): return "R"
        return None
    gside = [root_side(m.geom_bodyid[g]) for g in range(m.ngeom)]
    cur = {}
    steps_log = []
    orig_td = w._touchdown
    def td(step, replan=True):
        cur['land'] = w.time
        s = dict(t=w.time, side=step.side, travel=float(np.hypot(*(step.end[:2]-step.start[:2]))),
                 turn=float(wrap(step.end[3]-step.start[3])), ss=step.t_land-step.t_lift, **{k: v for k, v in cur.items() if k != 'land'})
        steps_log.append(s)
        cur.clear()
        return orig_td(step, replan)
    w._touchdown = td
    orig_rec = w._recover
    def rec(*a, **k):
        cur['rec'] = cur.get('rec', 0) + 1
        cur.setdefault('rec_t', []).append(round(w.time, 2))
        return orig_rec(*a, **k)
    w._recover = rec
    orig_update = w.update
    def upd(prop):
        cmd = orig_update(prop)
        # hip yaw margins
        for n in ("leftHipYaw", "rightHipYaw"):
            q = prop.q[jn.index(n)]; lo, hi = lim[n]
            marg = min(q - lo, hi - q)
            cur[n] = min(cur.get(n, 9), marg)
            cur[n+'_cmd'] = min(cur.get(n+'_cmd', 9), min(cmd.q[jn.index(n)] - lo, hi - cmd.q[jn.index(n)]))
        e = getattr(w, 'dcm_error', None)
        if e is not None:
            yaw = w._mean_yaw() if hasattr(w, '_mean_yaw') else 0.0
            el = np.array([[np.cos(yaw), np.sin(yaw)], [-np.sin(yaw), np.cos(yaw)]]) @ e[:2]
            cur['dcm_x'] = max(cur.get('dcm_x', 0), abs(el[0])); cur['dcm_y'] = max(cur.get('dcm_y', 0), abs(el[1]))
        return cmd
    w.update = upd
    orig_step = sim.step
    def sstep(torque):
        sat = np.abs(torque) >= sim.effort * 0.999
        if sat.any():
            for i in np.nonzero(sat)[0]:
                cur.setdefault('sat', set()).add(jn[i])
        orig_step(torque)
        for c in d.contact[:d.ncon]:
            a, b = gside[c.geom1], gside[c.geom2]
            if a and b and a != b:
                cur['ffcol'] = cur.get('ffcol', 0) + 1
    sim.step = sstep
    if PA:
        rng = np.random.default_rng(900 + seed); fell = None; tgt = np.zeros(2); ok = arr = None
        for k in range(int(60.0 / sim.dt)):
            if k % int(2.0 / sim.dt) == 0:
                here = sim.pelvis_position()[:2] if k == 0 else w.state.pelvis[:2]
                tgt = here + rng.uniform(-1.0, 1.0, 2)
                w.set_target(*tgt)
                cur.setdefault('tgt', []).append(np.round(tgt - w._midpoint(), 2).tolist() if k else None)
            run.step()
            if walk_table.fallen(sim):
                fell = sim.time; break
        ok = fell is None
    else:
        tgt = random_target(seed)
        ok, arr, fell, err = walk_to(run, tgt, 10 + 3 * np.hypot(*tgt))
    print(f"seed {seed} tgt {np.round(tgt,2)} brg {np.degrees(np.arctan2(tgt[1], tgt[0])):.0f} ok {ok} arr {arr} fell {fell}")
    steps_log.append(dict(t=w.time, side='(fall/end)', travel=0, turn=0, ss=0, **cur))
    for s in steps_log:
        print(f"  t {s['t']:.2f} {s['side']:5s} trav {s['travel']:.2f} turn {s['turn']:+.2f} ss {s['ss']:.2f} "
              f"dcm x {s.get('dcm_x',0):.3f} y {s.get('dcm_y',0):.3f} hipyaw L {s.get('leftHipYaw',9):.2f}/{s.get('leftHipYaw_cmd',9):.2f} R {s.get('rightHipYaw',9):.2f}/{s.get('rightHipYaw_cmd',9):.2f} "
              f"tgt {s.get('tgt','')} rec {s.get('rec_t','')} sat {sorted(s.get('sat',[]))} ffcol {s.get('ffcol',0)}")
