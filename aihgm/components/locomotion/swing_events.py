"""The swing foot's contact events (:class:`SwingContacts`): its lift-off, a landing before the planned one (the step
ends at once) and a blocked swing (the foot ran into something: it lands where it is)."""

from __future__ import annotations

import numpy as np

from aihgm.components.locomotion import gait
from aihgm.components.locomotion.footsteps import rot
from aihgm.components.locomotion.params import WalkParams


class SwingContacts:
    """Watches the swinging foot's F/T and contact belief each tick and acts on the planner ``plan``
    (:class:`.planner.GaitPlanner`). Counters: ``early_touchdowns``, ``blocked_swings``."""

    def __init__(self, plan, params: WalkParams):
        self.plan, self.p = plan, params
        self.early_touchdowns = 0
        self.blocked_swings = 0

    def check(self, prop, st, swinging: gait.Step | None) -> None:
        """The tick's events for ``swinging`` (the step swinging at the tick's start; None: none)."""
        if swinging is None:
            return
        p, plan = self.p.swing, self.plan
        if not st.contact.get(swinging.side):
            plan.released = swinging  # the swing foot has left the ground
        if p.early_touchdown and plan.released is swinging and st.contact.get(swinging.side) and \
                plan.time > swinging.t_lift + p.early_touchdown_phase * (swinging.t_land - swinging.t_lift) and \
                swinging.t_land - plan.time > 0.02:
            self.early_touchdown(swinging)
        elif p.block_force and plan.released is swinging and swinging.side in prop.foot_force and \
                swinging is not plan.blocked and plan.steps and plan.steps[0] is swinging:
            phase = (plan.time - swinging.t_lift) / (swinging.t_land - swinging.t_lift)
            if self.swing_push(swinging, prop.foot_force[swinging.side]) > p.block_force and 0.15 < phase < 0.85:
                self.swing_blocked(swinging)

    def swing_push(self, swing: gait.Step, force) -> float:
        """The horizontal force on a swinging foot that the blocked-swing test reads: the F/T's, less (with the swing's
        ``block_inertia`` = m) the force m a its planned acceleration needs, |R(ψ) f_xy − m a_xy|."""
        f = np.asarray(force[:2], float)
        if self.p.swing.block_inertia:
            acc, pose = self.plan.sole_acceleration(swing, self.plan.time)
            f = rot(pose[3]) @ f - self.p.swing.block_inertia * acc[:2]
        return float(np.hypot(f[0], f[1]))

    def swing_blocked(self, step: gait.Step) -> None:
        """The swing foot's F/T feels a horizontal push mid-swing (it ran into something): it lands where it is now
        within ``block_land_time`` instead of shoving on, and the steps after it are re-planned from there."""
        p, plan = self.p, self.plan
        t = plan.time
        here = plan.swing_pose(step, t)
        end = step.end.copy()
        end[:2] = here[:2]
        t_land = t + p.swing.block_land_time
        if p.swing.block_no_later:
            t_land = min(t_land, max(step.t_land, t + 0.12))
        new = gait.retarget(step, t, end, t_land, p.timing.swing_height, p.timing.lift_fraction)
        plan.blocked = new
        self.blocked_swings += 1
        plan.replace_swing(step, new, plan.quick_left)

    def early_touchdown(self, step: gait.Step) -> None:
        """The swing foot's F/T reports contact before the planned landing: the step ends now and the rest of the
        timeline moves earlier by as much (re-planned from the measured feet as at any touchdown)."""
        plan = self.plan
        shift = step.t_land - plan.time
        if np.hypot(*(step.end[:2] - step.start[:2])) < self.p.swing.early_touchdown_shift_min_travel:
            shift = 0.0  # the foot is down; the next lift keeps its time
        step.t_land = plan.time
        self.early_touchdowns += 1
        plan.shift_timeline(-shift)
        knots_before = plan.knots
        plan.touchdown(step)
        if plan.knots is knots_before and plan.steps:  # not re-planned: the same footholds, earlier
            plan.shift_timeline(0.0)
