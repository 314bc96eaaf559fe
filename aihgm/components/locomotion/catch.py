"""The catch (push recovery by stepping): :class:`CatchPolicy` is the interface the walker drives,
:class:`CaptureStepCatch` the capture-point step adjustment it uses.

Each tick the walker calls :meth:`CatchPolicy.act` after the planner's own events (touchdowns, blocked swings, the
slope's limit) and before the CoM reference advances; a policy re-aims the swing (or next) step through the planner
(:meth:`.planner.GaitPlanner.catch_step`, :meth:`~.planner.GaitPlanner.replace_swing`). The planner asks it
:attr:`~CatchPolicy.catching` (the stop and the feedback's DCM wait for a catch to settle) and
:meth:`~CatchPolicy.lift_after_landing` (when the next swing lifts after a touchdown)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from aihgm.components.locomotion import gait
from aihgm.components.locomotion.com_plan import clip_to_polygon, convex_hull, dcm_offset
from aihgm.components.locomotion.footsteps import next_footstep, other, rot, wrap
from aihgm.components.locomotion.impulse import ImpulseObserver
from aihgm.components.locomotion.leg_ik import SIDES, plane_height
from aihgm.components.locomotion.params import WalkParams
from aihgm.components.locomotion.preview import GRAVITY
from aihgm.components.locomotion.sole import SOLE_MAX, SOLE_MIN, sole_cop
from aihgm.components.locomotion.step_qp import choose_step, nearest_in_regions, reach_regions


_SOLE_CORNERS = np.array([[SOLE_MIN[0], SOLE_MIN[1]], [SOLE_MAX[0], SOLE_MIN[1]], [SOLE_MAX[0], SOLE_MAX[1]],
                          [SOLE_MIN[0], SOLE_MAX[1]]])  # a sole's outline about its centre (its frame)


def estimated_dcm(st, w: float, height: float, mass: float, est=None) -> np.ndarray:
    """The estimated DCM ξ = c + ċ/ω; with an estimator ``est`` the CoM velocity that the centroidal angular momentum
    L borrows is given back, ξ + (L_y, −L_x) / (m h ω) (L from the estimator's last configuration and velocity)."""
    xi = st.com[:2] + st.com_velocity[:2] / w
    if est is None:
        return xi
    L = est.angular_momentum()
    return xi + np.array([L[1], -L[0]]) / (mass * height * w)


class CatchPolicy:
    """What the walker asks of a catch policy. ``plan``: the walker's :class:`.planner.GaitPlanner`; ``est``: its
    base-state estimator; ``params``: its :class:`.params.WalkParams`; ``mass``: the robot's modelled mass (kg).

    Counters and read-outs the walker reports: ``recoveries`` (steps re-aimed), ``last_recovery`` (a dict describing
    the last one, once there is one)."""

    def __init__(self, plan, est, params: WalkParams, mass: float):
        self.plan, self.est, self.p, self.mass = plan, est, params, mass
        self.recoveries = 0

    @property
    def catching(self) -> bool:
        """A catch is under way (the planner's stop waits; the DCM feedback reads the plain DCM)."""
        return bool(self.plan.quick_left)

    def act(self, prop, st) -> None:
        """One tick on proprioception ``prop`` and the base-state belief ``st``: re-aim steps through the planner."""

    def lift_after_landing(self, step: gait.Step) -> float:
        """When the next swing lifts after ``step`` landed (the planner's ``steps[0]`` is that next step)."""
        return self.plan.steps[0].t_lift

    def dcm(self, st, w: float, momentum: bool) -> np.ndarray:
        """The estimated DCM of ``st`` (with ``momentum``: its angular-momentum correction, :func:`estimated_dcm`)."""
        return estimated_dcm(st, w, self.plan.com_height, self.mass, self.est if momentum else None)


class CaptureStepCatch(CatchPolicy):
    """Capture-point step adjustment (the parameters' ``catch``): when the low-passed DCM error (estimate − the CoM
    reference's) exceeds the threshold the CoM reference restarts from the estimate and the swing (or next) step is
    re-aimed at where the DCM will be at its touchdown (:meth:`recover`), after a push is over (the external-impulse
    observer); an amputee's foot swinging off the stump is placed by the step-to-step capture
    (:meth:`amputee_capture`); after a landing the next swing may lift sooner while the DCM runs ahead
    (:meth:`lift_after_landing`).

    Read-outs: ``filtered_error`` (the low-passed DCM error, world x, y), ``recovering`` (the error has not settled
    below half the threshold since the last catch), ``impulse`` (the :class:`.impulse.ImpulseObserver`)."""

    def __init__(self, plan, est, params: WalkParams, mass: float):
        super().__init__(plan, est, params, mass)
        self.filtered_error = np.zeros(2)  # low-passed DCM error
        self.recovering = False
        self.stump, self.foot_sides = plan.stump, plan.foot_sides
        self.impulse = ImpulseObserver(mass, params.period, params.catch.impulse_window, params.catch.impulse)
        self.standing_swing: gait.Step | None = None  # the standing step while it swings (:meth:`adapt_standing_step`)
        self.standing_lift_time = 0.0

    @property
    def catching(self) -> bool:
        """A catch is under way: the DCM error has not settled, or quick steps after a catch are still to come."""
        return bool(self.recovering or self.plan.quick_left)

    def act(self, prop, st) -> None:
        p, plan = self.p, self.plan
        ct = p.catch
        captured = self.stump and p.amputee.capture and plan.mode == "walk" and plan.steps and \
            plan.steps[0].side in self.foot_sides  # the foot's step off the stump: placed by the capture alone
        if captured and plan.steps[0].t_lift <= plan.time:
            self.amputee_capture(st)
        self.observe_impulse(prop, st)
        if self.standing_swing is not None and self.adapt_standing_step(prop, st):
            return
        if ct.standing_margin is not None and plan.mode == "stand" and not self.stump:
            self.standing_step(prop, st)
            return
        if ct.enabled and plan.mode == "walk" and plan.steps and not captured:
            w = np.sqrt(GRAVITY / plan.com_height)
            err = self.dcm(st, w, momentum=ct.trigger_momentum) - plan.reference_dcm(w)
            self.filtered_error += ct.filter * (err - self.filtered_error)
            lateral = ct.threshold if ct.threshold_lateral is None else ct.threshold_lateral
            local = rot(plan.mean_yaw()).T @ self.filtered_error  # sagittal, lateral
            size = np.hypot(local[0], local[1] * ct.threshold / lateral)  # on the sagittal threshold's scale
            fresh = ct.blank and any(0 < self.est.contact_age[f] <= ct.blank for f in self.foot_sides)
            again = ct.again_time is not None and plan.steps[0] is plan.reaimed and \
                plan.steps[0].t_land - plan.time < ct.again_time  # re-aimed already, landing soon
            if size > ct.threshold and not fresh and not self.push_growing():
                if not again:  # (a swing re-aimed already and landing soon counts as too late, as in ``recover``)
                    self.recover(prop, st, w, reset=not self.recovering)
                self.recovering = True
            elif size < 0.5 * ct.threshold:
                self.recovering = False

    def push_growing(self) -> bool:
        """A push is still under way (``push_wait``): the observed impulse grew this tick, first seen at most
        ``push_wait`` s ago; the step is re-aimed once it is over, on the DCM that the whole push left."""
        ct = self.p.catch
        return bool(ct.push_wait) and self.impulse.growing(self.plan.time, ct.push_wait)

    def observe_impulse(self, prop, st) -> None:
        """Feed the external-impulse observer (``push_wait``): the ground reaction is the feet's F/T rotated to the
        world by the soles' attitude (the sensor reads the foot's force on the ground, hence the sign); legs without a
        sensor (a stump) leave it blind, so it is off for an amputee."""
        if not self.p.catch.push_wait or self.stump:
            return
        force = np.zeros(2)
        for s, f in prop.foot_force.items():
            force -= (st.soles[s][1] @ np.asarray(f, float))[:2]
        self.impulse.update(self.plan.time, st.com_velocity, force)

    def recover(self, prop, st, w: float, reset: bool = True) -> None:
        """Capture-point step adjustment: re-aim the swing (or next) step at the DCM's touchdown position.

        The CoM reference restarts from the estimated CoM state. With the stance ZMP u held until the touchdown in T
        the DCM goes to ξ_T = u + (ξ − u) e^{ωT}; the step lands at ξ_T − b, with b the nominal plan's DCM offset from
        that foothold (its reference DCM at the nominal touchdown less the nominal foothold), clipped to what the leg
        reaches without crossing the stance leg. Later steps are re-planned from the new foothold with short timing.
        """
        p, plan = self.p, self.plan
        ct, t = p.catch, plan.time
        step = plan.steps[0]
        if step.t_land - t < 0.12:  # too late to re-aim this one: the next replanning catches it
            return
        stance = other(step.side)
        u = step.stance if step.stance_end is None else (np.asarray(step.stance) + step.stance_end) / 2
        if ct.cop_weight:
            cop = self.measured_cop(prop, st, stance)
            if cop is not None:
                u = u + ct.cop_weight * (cop - u)
        f = plan.feet[stance]
        R = rot(f[3])
        T = min(step.t_land - t, max(ct.swing_left, step.t_lift - t + ct.ss_time * 0.6))
        xi = self.dcm(st, w, momentum=ct.momentum)
        xi_ref = plan.reference_dcm(w)
        xi_T = u + (xi - u) * np.exp(ct.capture_omega * w * T)
        # the nominal DCM offset of the planned step (its length and width, the recovery timing that follows)
        nominal = R.T @ (step.end[:2] - f[:2])
        sgn = 1.0 if step.side == "left" else -1.0
        b = dcm_offset(float(nominal[0]), abs(float(nominal[1])), w, ct.ss_time + ct.ds_time, sgn)
        target = xi_T - rot(step.end[3]) @ b
        if ct.share != 1.0:  # the catch takes this share of its move off the planned foothold
            target = step.end[:2] + ct.share * (target - step.end[:2])
        if ct.min_lead:  # ξ_T leads the foothold by at least d along the stance heading
            e = R[:, 0]
            target = target - max(0.0, ct.min_lead - e @ (xi_T - target)) * e
        # the nearest foothold the leg reaches (with ``cross``, a crossing step in front of or behind the stance foot)
        local = nearest_in_regions(R.T @ (target - f[:2]), self.reach(sgn))
        end = step.end.copy()
        end[:2] = f[:2] + rot(f[3]) @ local
        if ct.clip_turn and ct.max_turn:  # the catch turns no more than ``max_turn``
            d = wrap(end[3] - f[3])
            lim = ct.max_turn[0] if d * sgn >= 0 else ct.max_turn[1]
            end[3] = f[3] + float(np.clip(d, -lim, lim))
        n = plan.ground_normal(stance)  # on a slope the re-aimed foothold's height is on the stance foot's plane
        if n[2] < 1.0:
            end[2] = plane_height(f, n, end[0], end[1])
        self.last_recovery = dict(t=t, side=step.side, T=T, err=(xi - xi_ref).round(3), nominal=step.end[:2].round(3),
                                  new=end[:2].round(3), reset=reset, xi=xi.round(3), u=np.round(u, 3),
                                  xi_T=xi_T.round(3))
        if reset:
            plan.pc.reset(st.com[:2], st.com_velocity[:2])
            self.filtered_error[:] = 0.0
        new = gait.retarget(step, t, end, t + T, p.timing.swing_height, p.timing.lift_fraction)
        self.recoveries += 1
        plan.catch_step(step, new, ct.steps)

    def reach(self, side_sign: float) -> list:
        """The swing foot's reach boxes in the stance foot's frame (:func:`.step_qp.reach_regions` of ``catch``)."""
        ct = self.p.catch
        return reach_regions(side_sign, ct.reach_forward, ct.reach_backward, ct.reach_width_min, ct.reach_width_max,
                             ct.cross, ct.cross_clearance, ct.cross_behind)

    def standing_step(self, prop, st) -> None:
        """Standing, a step once the estimated DCM ξ leaves the feet's support polygon by ``standing_margin``: the
        step QP (:meth:`_qp_step`) for each foot as the swing foot, the cheaper one stepping; then every tick of its
        swing (:meth:`adapt_standing_step`) the QP again on the new DCM. One step: then the robot stands on the stance
        it stepped to (its target moves there), and steps again if the DCM leaves that stance too."""
        p, plan = self.p, self.plan
        ct, t = p.catch, plan.time
        w = np.sqrt(GRAVITY / plan.com_height)
        xi = self.dcm(st, w, momentum=ct.momentum)
        polygon = convex_hull(np.concatenate([plan.feet[s][:2] + _SOLE_CORNERS @ rot(plan.feet[s][3]).T for s in SIDES]))
        if np.hypot(*(clip_to_polygon(xi, polygon) - xi)) <= ct.standing_margin:
            return
        t_min, t_nom, t_max = ct.standing_time
        choices = {side: self._qp_step(side, xi, w, (t_min, t_max), t_nom) for side in SIDES}
        side = min(choices, key=lambda s: choices[s][0].cost)
        choice, end = choices[side]
        stance = other(side)
        lift = t + ct.standing_lift
        step = gait.Step(side, plan.feet[side].copy(), end, plan.stance_zmp(plan.feet, stance), lift, lift + choice.time,
                         normal_start=plan.ground_normal(side), normal_end=plan.ground_normal(stance))
        self.recoveries += 1
        self.recovering = True
        plan.pc.reset(st.com[:2], st.com_velocity[:2])
        plan.mode = "walk"
        self._commit_standing_step(step, step, choice, xi)

    def adapt_standing_step(self, prop, st) -> bool:
        """A tick of the standing step's swing: the QP again on the current DCM, about the stance sole's measured CoP
        (``cop_weight`` of the way from the planned ZMP), landing between ``standing_time``'s minimum less the time
        gone and the planned landing plus 0.1 s; False once the step has landed or is about to (the walking catch then
        takes over)."""
        p, plan = self.p, self.plan
        ct, t = p.catch, plan.time
        step = self.standing_swing
        if not (plan.mode == "walk" and plan.steps and plan.steps[0] is step and step.t_land - t > 0.1):
            self.standing_swing = None
            return False
        w = np.sqrt(GRAVITY / plan.com_height)
        xi = self.dcm(st, w, momentum=ct.momentum)
        start = max(t, step.t_lift)  # the ZMP is on the stance foot from the lift on
        xi_lift = xi if t >= step.t_lift else step.stance + (xi - step.stance) * np.exp(w * (step.t_lift - t))
        cop = self.measured_cop(prop, st, other(step.side)) if t >= step.t_lift else None
        gone = start - self.standing_lift_time
        t_range = (max(0.1, ct.standing_time[0] - gone), max(0.1, step.t_land - start + 0.1))
        choice, end = self._qp_step(step.side, xi_lift, w, t_range, step.t_land - start, cop)
        new = gait.retarget(step, t, end, start + choice.time, p.timing.swing_height, p.timing.lift_fraction)
        self._commit_standing_step(step, new, choice, xi)
        return True

    def _qp_step(self, side: str, xi, w: float, t_range, t_nom: float, cop=None):
        """The step QP (:func:`.step_qp.choose_step`) for ``side`` swinging, in the stance foot's frame: the ZMP u0 its
        planned stance ZMP (moved ``cop_weight`` toward a measured ``cop``), the foothold nominally where the foot
        stands, the DCM at touchdown level with the new foothold and half way back across to the stance foot, over its
        own side and, with ``cross``, the crossing regions. Returns (the choice, its foothold in the world)."""
        plan, ct = self.plan, self.p.catch
        f = plan.feet[other(side)]
        R, sgn = rot(f[3]), (1.0 if side == "left" else -1.0)
        u0 = plan.stance_zmp(plan.feet, other(side))
        if cop is not None:
            u0 = u0 + ct.cop_weight * (cop - u0)
        u_nom = R.T @ (plan.feet[side][:2] - f[:2])
        choice = choose_step(R.T @ (np.asarray(xi, float) - f[:2]), R.T @ (u0 - f[:2]), u_nom,
                             np.array([0.0, -u_nom[1] / 2]), t_nom, w, t_range, self.reach(sgn))
        end = plan.feet[side].copy()
        end[:2] = f[:2] + R @ choice.location
        return choice, end

    def _commit_standing_step(self, step: gait.Step, new: gait.Step, choice, xi) -> None:
        """``new`` replaces the standing step ``step``, the plan's only step; the ZMP then rests on the new stance."""
        plan = self.plan
        if step is new:
            self.standing_lift_time = new.t_lift
        self.standing_swing = new
        self.last_recovery = dict(t=plan.time, side=new.side, T=choice.time, xi=np.round(xi, 3), new=new.end[:2].round(3),
                                  region=choice.region, standing=True)
        if plan.released is step:
            plan.released = new
        plan.steps = [new]
        feet = {**plan.feet, new.side: new.end}
        plan.target = plan.rest_zmp(feet)
        plan.final_planned = True
        plan.knots = gait.zmp_knots(plan.time, plan.zmp_now(), plan.steps, plan.target, self.p.timing.end_time)

    def measured_cop(self, prop, st, side: str) -> np.ndarray | None:
        """A loaded sole's measured CoP (foot F/T, clipped to the sole) in the world's horizontal plane, else None."""
        if side not in prop.foot_force or st.load.get(side, 0.0) < self.p.sole.load:
            return None
        local = np.clip(sole_cop(prop.foot_force[side], prop.foot_torque[side]), SOLE_MIN, SOLE_MAX)
        pos, R = st.soles[side]
        return (np.asarray(pos, float) + R @ np.array([local[0], local[1], 0.0]))[:2]

    def amputee_capture(self, st) -> None:
        """The foot swings with the stump the only support: re-aim it at the capture point (the amputee's
        ``capture``)."""
        p, plan = self.p, self.plan
        a, ct, t = p.amputee, p.catch, plan.time
        step = plan.steps[0]
        T = step.t_land - t
        if T < a.capture_stop:
            return
        w = np.sqrt(GRAVITY / plan.com_height)
        stance = other(step.side)
        u = st.soles[stance][0][:2]  # the stump's contact point now (it rolls)
        f = plan.feet[stance]
        xi = self.dcm(st, w, momentum=a.capture_momentum)
        target = u + (xi - u) * np.exp(a.capture_omega * w * T) - (plan.plan_dcm(step.t_land, w) - step.end[:2])
        R = rot(f[3])
        sgn = 1.0 if step.side == "left" else -1.0
        if a.capture_sagittal != 1.0:  # part of the way along the stump's heading
            hold = plan.foothold(stance)
            nominal = next_footstep(hold, *plan.goal(hold, p.limits))[0].xy
            target = nominal + R @ (np.array([a.capture_sagittal, 1.0]) * (R.T @ (target - nominal)))
        # the nearest foothold the leg reaches (with ``cross``, a crossing step in front of or behind the stance foot)
        local = nearest_in_regions(R.T @ (target - f[:2]), self.reach(sgn))
        end = step.end.copy()
        end[:2] = f[:2] + R @ local
        new = replace(step, end=end)  # the same swing (its lift and height profile), its foothold moved
        plan.replace_swing(step, new, 0)

    def lift_after_landing(self, step: gait.Step) -> float:
        """The next swing's lift after ``step`` landed: as planned, or with ``ds_land_lead`` no later than
        ``ds_land_time`` from now while the estimated DCM leads the landed sole along its heading (backward for a swing
        that moved back) by more than that lead: the ZMP goes onto the new stance foot at once rather than letting the
        DCM run on over the old one."""
        plan = self.plan
        ct, nxt = self.p.catch, plan.steps[0]
        if ct.ds_land_lead is None or step.side not in self.foot_sides or plan.state is None or \
                nxt.t_lift <= plan.time or (ct.ds_land_catch_only and not plan.quick_left):
            return nxt.t_lift
        w = np.sqrt(GRAVITY / plan.com_height)
        f = plan.feet[step.side]
        R = rot(f[3])
        back = (R.T @ (step.end[:2] - step.start[:2]))[0] < 0  # a swing moving back: the lead is backward
        lead = (R.T @ (self.dcm(plan.state, w, momentum=ct.momentum) - f[:2]))[0] * (-1.0 if back else 1.0)
        if lead <= ct.ds_land_lead:
            return nxt.t_lift
        return min(nxt.t_lift, plan.time + ct.ds_land_time)
