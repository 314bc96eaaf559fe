"""The walking controller's parameters (:class:`WalkParams`), grouped by the part of the controller that reads them:
the gait's timing and step limits, the footstep and timeline planner (:class:`PlannerConfig`), the swing's contact
events (:class:`SwingConfig`), the slope's step limit (:class:`SlopeConfig`), the catch (:class:`CatchConfig`), the
whole-body commander (:class:`CommanderConfig`) and its sole admittance (:class:`SoleConfig`), the base-state
estimator (:class:`EstimatorConfig`), an amputee's gait (:class:`AmputeeConfig`) and carrying a load
(:class:`CarryConfig`). The measurements that chose the defaults are in ``paper/robustness/walk_notes.md``
("Parameter notes moved from params.py")."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from aihgm.components.locomotion import gait
from aihgm.components.locomotion.footsteps import StepLimits


@dataclass(frozen=True)
class PlannerConfig:
    """The footstep and timeline planner: the stance ZMP, step timing rules, turning and speeding-up limits, the
    stop."""

    zmp_inward: float = 0.03  # m, single-support ZMP reference shifted from the sole centre toward the other foot
    zmp_forward: float = 0.0  # m, ... and forward
    # a step turning in place (the foot moving less than ``short_step_travel``, turning more than ``short_step_turn``)
    # has the single support ``short_step_ss_time`` (None: the nominal one)
    short_step_ss_time: float | None = 0.55  # s
    short_step_travel: float = 0.25  # m
    short_step_turn: float = 0.15  # rad
    # a step that travels farther but turns more than ``short_step_turn`` has at most this single support (None: the
    # nominal one)
    turn_step_ss_time: float | None = 0.65  # s
    # the stop: a closing step (the one after the step that arrives) that would move its foot less than
    # ``final_skip_travel`` and turn it less than ``final_skip_turn`` is not taken; the robot stands on the feet as
    # they are (0: always taken)
    final_skip_travel: float = 0.22  # m
    final_skip_turn: float = 0.1  # rad
    # the closing step (the one that brings the feet side by side at the target, not on an amputee) has this single
    # support (None: the nominal one)
    closing_ss_time: float | None = 0.35  # s
    # turning while walking: a plan made while the estimated CoM moves faster than ``turn_moving_speed`` turns each
    # step no more than ``turn_limits_moving`` (out, in rad; None: as ``limits``); from standing, ``limits``
    turn_limits_moving: tuple | None = None
    turn_moving_speed: float = 0.25  # m/s
    # speeding up over steps: a planned step leads its stance foot (along its own heading) by at most the stance
    # foot's lead over the foot before it plus ``max_lead_increase`` (None: off); not the first step from standing
    # nor a plan with a fixed first step (a catch, a blocked swing, the slope's limit)
    max_lead_increase: float | None = None  # m
    measured_feet: bool = True  # re-anchor the footholds on the estimator's feet at each touchdown


@dataclass(frozen=True)
class SwingConfig:
    """The swing foot: its yaw profile and the contact events that end or cut short a swing."""

    # the swing foot's yaw turns over [m, 1 − m] of its swing (None: as its horizontal motion, the timing's
    # ``lift_fraction``)
    yaw_lift: float | None = None
    early_touchdown: bool = True  # a swing foot's F/T contact late in the swing ends the step at once
    early_touchdown_phase: float = 0.9  # of the swing, from which a contact counts as the landing
    # an early landing moves the rest of the timeline earlier, only for a step moving the foot at least this far
    early_touchdown_shift_min_travel: float = 0.25  # m
    # blocked swing: a horizontal F/T force on a swinging foot above ``block_force`` (mid-swing) makes it land where
    # it is within ``block_land_time`` (0: off)
    block_force: float = 400.0  # N
    block_land_time: float = 0.3  # s
    block_no_later: bool = False  # ... but no later than planned
    # the test's force less this mass times the sole's planned horizontal acceleration (None: off)
    block_inertia: float | None = None  # kg


@dataclass(frozen=True)
class SlopeConfig:
    """Steps on and from a sloped stance sole."""

    # the step length limit from a stance sole on a planned slope, tilted beyond the sole's ``deadband`` (None: as on
    # level ground)
    max_forward: float | None = 0.15  # m
    # the same limit for a step planned before its stance sole conformed: until this phase of its swing (None: off), a
    # step whose stance sole is now believed tilted beyond ``tilt`` and whose foothold lies more than ``max_forward``
    # ahead of it (stance frame) is shortened to that, its height on the stance plane, and the steps after it
    # re-planned
    limit_phase: float | None = None
    ss_time: float | None = None  # s, the single support of steps from a sole tilted beyond ``tilt`` (None: nominal)
    tilt: float = 0.05  # rad


@dataclass(frozen=True)
class CatchConfig:
    """The catch (capture-point step adjustment, push recovery): when the low-passed DCM error exceeds ``threshold``
    the CoM reference restarts from the estimate, the swing (or next) step is re-aimed at where the DCM will be at its
    touchdown (less the nominal offset), landing no later than ``swing_left`` from now, and the steps after it are
    re-planned with the shorter ``ss_time``."""

    enabled: bool = True
    threshold: float = 0.075  # m, on the low-passed DCM error
    threshold_lateral: float | None = None  # m, the threshold across the walking direction (None: the same)
    filter: float = 0.4  # the DCM error's low-pass weight per tick
    swing_left: float = 0.25  # s
    ss_time: float = 0.60  # s, single support of the quick steps after a catch
    ds_time: float = 0.15  # s, their double support
    # a double support that follows the DCM (None: off): at a touchdown the next swing lifts at most ``ds_land_time``
    # after it while the estimated DCM leads the landed sole along its heading by more than ``ds_land_lead`` (the
    # lead is backward for a swing that moved back)
    ds_land_lead: float | None = None  # m
    ds_land_time: float = 0.02  # s
    ds_land_catch_only: bool = False  # only at the landings of a catch and the quick steps after it
    steps: int = 2  # steps after the re-aimed one that keep the short timing
    # ticks after a foot's contact onset in which no step adjustment fires (the landing impact fakes a push; 0: off)
    blank: int = 1
    # s: a re-aimed step is re-aimed again only while at least this long remains to its landing (None: any time)
    again_time: float | None = 0.25
    max_turn: tuple | None = (0.40, 0.20)  # rad (out, in): the quick steps turn no more (None: as ``limits``)
    clip_turn: bool = False  # ... nor the re-aimed step itself, from its stance foot (off: it keeps its planned yaw)
    max_forward: float | None = None  # m, the quick steps after a catch advance no more (None: as ``limits``)
    # external-impulse observer: the horizontal momentum change less the measured ground reaction's impulse over the
    # last ``impulse_window`` s, J = m (ċ(t) − ċ(t − W)) − ∫ Σ_feet R_sole f_sole dt (trapezoid over the ticks), is
    # what pushed the robot from outside. While the observed impulse (above ``impulse``) still grows, first seen at
    # most ``push_wait`` s ago, the catch step waits (0: off, and the observer with it)
    push_wait: float = 0.08  # s
    impulse: float = 45.0  # N·s
    impulse_window: float = 0.2  # s
    # the catch's DCM prediction ξ_T = u + (ξ − u) e^{ωT} about u moved this fraction of the way from the planned
    # stance ZMP to the stance sole's measured CoP (F/T, clipped to the sole; 0: the planned ZMP)
    cop_weight: float = 0.5
    # the catch's DCM gives back the CoM velocity that the centroidal angular momentum borrows (a fast swing leg):
    # ξ = c + (ċ + (L_y, −L_x) / (m h)) / ω
    momentum: bool = True
    share: float = 0.9  # the catch foothold moves this share of the way from the planned one to ξ_T − b
    # speed terms: the trigger's DCM error on the momentum-corrected DCM, the catch's prediction
    # ξ_T = u + (ξ − u) e^{κωT} with κ = ``capture_omega``, and a catch foothold moved back along the stance heading
    # until ξ_T leads it by at least ``min_lead`` (0: off)
    trigger_momentum: bool = False
    capture_omega: float = 1.0
    min_lead: float = 0.0  # m
    reach_forward: float = 0.55  # m, reachable foothold relative to the stance foot (its frame)
    reach_backward: float = 0.40  # m
    reach_width_min: float = 0.17  # m, no leg crossing
    reach_width_max: float = 0.45  # m
    # standing (the planner's "stand"): a step when the estimated DCM lies ``standing_margin`` outside the feet's
    # support polygon (None: off), its foot, foothold and timing by the step QP (:mod:`.step_qp`) over both feet,
    # landing ``standing_time`` (min, nominal, max) s from now, lifting ``standing_lift`` s from now (the ZMP onto the
    # stance foot); a crossing step may land up to ``cross`` m past the stance foot's centre line, ``cross_clearance``
    # in front of or behind it (0: none)
    standing_margin: float | None = None  # m (the standing tasks' walker: 0)
    standing_time: tuple = (0.3, 0.45, 0.8)  # s
    standing_lift: float = 0.04  # s
    cross: float = 0.0  # m (also the walking catch's re-aimed step: 0.1 m took sideways pushes from 4/20 to 11/20 at
    # random phases but the table's obstacles to 7/10 and its push from the front to 8/10, walk_notes.md)
    cross_clearance: float = 0.25  # m
    cross_behind: bool = True  # ... or only in front of it (False)


@dataclass(frozen=True)
class SoleConfig:
    """Sole admittance (foot damping after Kajita et al. 2010): a loaded sole's commanded tilt δ turns at
    δ̇ = F_z (p − clip(p, p_d ± band)) / D toward the measured moment (p, p_d: measured and planned CoP,
    D = ``admittance``; 0: off), only growing, and never beyond the sole's measured tilt (level inside ``deadband``);
    resting flat (CoP ``follow_margin`` inside its edges) it moves toward its measured tilt by ``follow`` per tick;
    unloaded, the tilt decays by ``release`` per tick."""

    admittance: float = 30.0  # N·m·s/rad
    band: float = 0.02  # m
    deadband: float = 0.025  # rad
    max_tilt: float = 0.15  # rad, per axis
    load: float = 150.0  # N, below it the foot is unloaded
    release: float = 0.8  # per tick
    follow: float = 0.8  # per tick
    follow_margin: float = 0.03  # m
    # the planner takes a stance sole's commanded attitude as its ground plane: the next foothold's height and
    # attitude, followed by the swing until its descent; the landed sole starts at the attitude it swung to
    plan: bool = True
    plan_height_tolerance: float = 0.02  # m, a swing's foothold height off the stance plane by more is re-planned


@dataclass(frozen=True)
class CommanderConfig:
    """The whole-body commander: the commanded CoM's DCM feedback, the pelvis, the whole-body and swing-leg IK, the
    feedforward torques and the swing leg's damping."""

    dcm_gain: float = 0.5  # commanded CoM shift per m of DCM error (estimate − reference)
    dcm_feedback_max: float = 0.03  # m, the DCM feedback's shift of the commanded CoM is clipped here
    # the feedback's DCM gives back the CoM velocity that the centroidal angular momentum borrows, as the catch's
    # ``momentum``, while no catch is under way (a catch and its quick steps use the plain DCM)
    dcm_feedback_momentum: bool = False
    pelvis_drop: float = 0.0  # m below the initial standing height
    pelvis_drop_time: float = 0.0  # s over which the pelvis is lowered to it from the start (0: at once)
    # the pelvis yaw is the mean of the feet's yaws, a turning swing foot's taken with its yaw turning over [m, 1 − m]
    # of the swing (None: the foot's own)
    pelvis_yaw_lift: float | None = None
    gravity_ff: bool = True  # feedforward g(q) − Σ Jᵀf for the planned contact wrenches
    swing_inertia_ff: float = 1.0  # swing leg feedforward M_leg q̈_d for the planned sole acceleration (0: off)
    swing_from_estimate: bool = True  # swing leg IK from the estimated pelvis pose
    ik_iterations: int = 2
    # a swinging leg's joint damping, by joint-name suffix (N·m·s/rad)
    leg_damping: tuple = (("HipYaw", 40.0), ("HipRoll", 150.0), ("HipPitch", 150.0), ("KneePitch", 70.0))


@dataclass(frozen=True)
class EstimatorConfig:
    """The base velocity: the pelvis IMU's accelerometer fused with the legs' kinematic velocity in a Kalman filter
    (:class:`.estimator.VelocityFusion`; ``fusion`` False: kinematic only)."""

    fusion: bool = True
    q: float = 0.05  # m/s/√s, the integrated acceleration's noise
    r: float = 0.1  # m/s, the kinematic velocity's noise
    r_touchdown: float = 0.3  # m/s, its noise for ``touchdown_ticks`` after a foot's contact onset
    gate: float = 3.0  # σ, innovations beyond it are dropped
    touchdown_ticks: int = 2


@dataclass(frozen=True)
class AmputeeConfig:
    """An amputee (a leg whose contact is its stump, a point): the ZMP rests on the stump point in its stance, with a
    slower timing and shorter steps, a capture step onto the foot, the approach and the stop."""

    timing: gait.Timing = field(default_factory=lambda: gait.Timing(
        ss_time=0.9, ds_time=0.3, start_time=0.6, end_time=0.3, swing_height=0.05))
    max_forward: float = 0.14  # m
    width: float = 0.34  # m, nominal lateral distance between foot and stump
    reach_width_min: float = 0.17  # m, a re-aimed step keeps at least this width
    # in the foot's single support the planned ZMP rolls from ``zmp_roll`` behind to as far ahead of a point
    # ``zmp_roll_centre`` ahead of the sole centre (toward the toe) (0, 0: held at the centre)
    zmp_roll: float = 0.01  # m
    zmp_roll_centre: float = 0.01  # m
    roll_gain: float = 0.4  # the commanded pelvis rolls against the IMU's measured roll by this fraction of it
    stump_ss_time: float = 0.35  # s, single support on the stump (the foot swinging)
    foot_ds_time: float | None = 0.1  # s, the double support after the foot's landing (None: the timing's)
    stump_share: float = 0.2  # standing, the ZMP this far from the foot toward the stump
    # the step adjustment of the stump's swings (and, without ``capture``, of all steps) fires at this low-passed DCM
    # error (instead of the catch's ``threshold``), its steps with ``recover_ss_time``
    recover_threshold: float = 0.075  # m, sagittal
    recover_threshold_lateral: float = 0.075  # m
    recover_ss_time: float = 0.70  # s
    # step-to-step capture on the stump: while the foot swings its foothold is re-aimed every tick at ξ(T) − b,
    # ξ(T) = u + (ξ − u) e^{ωT} the DCM that the stump's point u carries it to by the landing, b the plan's own DCM
    # offset from that foothold at its landing; the steps after it are re-planned from it
    capture: bool = True
    capture_stop: float = 0.08  # s before the landing after which the foothold stays
    # the capture's DCM gives back the CoM velocity that the swinging leg borrows: ξ = c + (ċ + (L_y, −L_x) / (m h)) / ω
    capture_momentum: bool = True
    dcm_plan: bool = True  # the CoM reference follows the ZMP plan's exact DCM (no preview smoothing)
    dcm_gain: float | None = 1.0  # the DCM feedback gain of an amputee walking (None: the commander's ``dcm_gain``)
    capture_omega: float = 0.6  # κ of the capture's prediction u + (ξ − u) e^{κωT}
    # the double support onto the stump takes the ZMP this fraction of the way from the foot's stance ZMP to the
    # stump, jumping onto it at the lift (1: all the way)
    ds_reach: float = 1.0
    # the capture moves the foot this fraction of the way along the stump's heading from the planner's foothold to the
    # capture point (the whole way across it)
    capture_sagittal: float = 0.8
    # the approach (None: off): once the feet's midpoint is within ``approach`` of the target, the heading is held at
    # the bearing to the target then, the planner aims at the target's projection on that heading's line, moved
    # toward the target across it by at most ``approach_lateral``, re-plans at every landing, and the stump's step
    # beside the foot ends the walk; the planner's feet-together tolerance there is ``approach_arrive``
    approach: float | None = 1.3  # m
    approach_lateral: float = 0.2  # m
    approach_arrive: float | None = 0.09  # m (None: ``limits.arrive_distance``)
    start_stump: bool = True  # every amputee walk starts on the foot, the stump swinging first
    # crab compensation: the planned heading is the bearing to the target turned by the estimate of the crab angle γ,
    # which starts at ``crab`` toward the foot's side and, at each of the foot's landings, moves the fraction
    # ``crab_gain`` toward the angle between the mean yaw and the feet's midpoint's travel since the previous one
    # (0, 0: off)
    crab: float = 0.0  # rad
    crab_gain: float = 0.3
    # the stop at the foot's landing (None: off): on the approach, a foot landing that leaves the resting point within
    # ``stop_radius`` of the target, the foot no more than ``stop_stagger`` ahead of or behind the stump (its frame),
    # ends the walk there; standing, the walker counts as arrived while the resting point is within ``stand_radius``
    stop_radius: float | None = 0.13  # m
    stop_stagger: float = 0.15  # m
    stand_radius: float | None = 0.16  # m (None: ``stop_radius``)


@dataclass(frozen=True)
class CarryConfig:
    """Carrying a load (the walker's ``carrying``, its mass known or not)."""

    max_forward: float | None = None  # m, the steps are at most this long (None: as ``limits``)


@dataclass(frozen=True)
class WalkParams:
    """The steady gait (0.30 m steps, 0.30 m/s), the default of ``WalkingController`` and ``WalkRun``;
    ``aihgm run walk`` walks :meth:`fast_gait` unless ``--gait steady``. Change a group with
    ``replace(p, catch=replace(p.catch, threshold=0.08))``."""

    period: float = 0.04  # s, the stability level's tick
    preview_dt: float = 0.01  # s, the preview controller's sample
    preview_time: float = 1.6  # s
    timing: gait.Timing = field(default_factory=lambda: gait.Timing(end_time=0.05))
    limits: StepLimits = field(default_factory=lambda: StepLimits(max_forward=0.30, max_turn_out=0.50, max_turn_in=0.30,
                                                                  face_distance=0.4))
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    swing: SwingConfig = field(default_factory=SwingConfig)
    slope: SlopeConfig = field(default_factory=SlopeConfig)
    catch: CatchConfig = field(default_factory=CatchConfig)
    commander: CommanderConfig = field(default_factory=CommanderConfig)
    sole: SoleConfig = field(default_factory=SoleConfig)
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    amputee: AmputeeConfig = field(default_factory=AmputeeConfig)
    carrying: CarryConfig = field(default_factory=CarryConfig)

    # -- read-outs under their former flat names, for code written against them --------------------------------------
    @property
    def swing_block_land_time(self) -> float:
        """``swing.block_land_time``."""
        return self.swing.block_land_time

    @property
    def carry_max_forward(self) -> float | None:
        """``carrying.max_forward``."""
        return self.carrying.max_forward

    # -- derived gaits -------------------------------------------------------------------------------------------------
    def for_amputee(self) -> "WalkParams":
        """The parameters an amputee walks with: the amputee's timing, step limits, reach and catch thresholds, and
        the turning, timeline and catch terms of before the walking-speed tuning."""
        a = self.amputee
        return replace(self, timing=a.timing,
                       limits=replace(self.limits, max_forward=a.max_forward, width=a.width, max_turn_out=0.40,
                                      max_turn_in=0.20, face_distance=0.7),
                       catch=replace(self.catch, reach_width_min=a.reach_width_min, threshold=a.recover_threshold,
                                     threshold_lateral=a.recover_threshold_lateral, ss_time=a.recover_ss_time,
                                     max_turn=None, cop_weight=0.0, momentum=False, share=1.0),
                       planner=replace(self.planner, short_step_ss_time=None, final_skip_travel=0.0,
                                       turn_step_ss_time=None),
                       swing=replace(self.swing, early_touchdown_shift_min_travel=0.0))

    def for_carrying(self) -> "WalkParams":
        """The parameters with a load in the hands: steps at most ``carrying.max_forward``."""
        if self.carrying.max_forward is None:
            return self
        return replace(self, limits=replace(self.limits, max_forward=min(self.limits.max_forward,
                                                                         self.carrying.max_forward)))

    @classmethod
    def fast_gait(cls) -> "WalkParams":
        """The fast gait (``walk_notes.md``, speed rounds 11–13, stops 13–15): 0.45 m steps (0.35 m carrying a load,
        its mass known or not) with 0.65 s single support, speeding up by at most 0.2 m of lead per step after a
        turn, turns of 0.8 / 0.5 rad per step from standing (0.5 / 0.3 while walking) with the whole-body yaw spread
        over the swing, the DCM feedback on the momentum-corrected DCM outside catches, the momentum-corrected push
        trigger and its catch terms (quick steps after a catch at most 0.40 m), a double support that follows the DCM
        after a catch, a blocked-swing test that discounts the swing's own inertia, and the slope's in-swing step
        limit. ``aihgm run walk`` walks it unless ``--gait steady`` (the defaults of this class). Its measured counts:
        ``walk_notes.md``, "Parameter notes moved from params.py"."""
        p = cls()
        return replace(
            p, timing=replace(p.timing, ss_time=0.65),
            limits=replace(p.limits, max_forward=0.45, max_turn_out=0.8, max_turn_in=0.5),
            planner=replace(p.planner, turn_limits_moving=(0.5, 0.3), max_lead_increase=0.2),
            swing=replace(p.swing, yaw_lift=0.0, block_no_later=True, block_inertia=4.0),
            slope=replace(p.slope, limit_phase=0.3, ss_time=0.70),
            catch=replace(p.catch, trigger_momentum=True, min_lead=0.10, capture_omega=0.8, max_forward=0.40,
                          clip_turn=True, ds_land_lead=0.02, ds_land_catch_only=True, push_wait=0.0),  # (push_wait 0: walk_notes.md)
            commander=replace(p.commander, dcm_feedback_momentum=True, pelvis_yaw_lift=0.0),
            carrying=replace(p.carrying, max_forward=0.35))
