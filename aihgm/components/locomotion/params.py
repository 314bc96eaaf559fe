"""The walking controller's parameters (:class:`WalkParams`): timing, step limits, feedback gains, push recovery,
the base estimate's fusion, sole admittance and the amputee's gait, each with the measurement that chose its default
(``paper/robustness/walk_notes.md`` has the rest)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from aihgm.components.locomotion import gait
from aihgm.components.locomotion.footsteps import StepLimits


@dataclass(frozen=True)
class WalkParams:
    """The steady gait (0.30 m steps, 0.30 m/s), the default of ``WalkingController`` and ``WalkRun``;
    ``aihgm run walk`` walks :meth:`fast_gait` unless ``--gait steady``. Each default is commented with the
    measurement that chose it."""

    period: float = 0.04  # s, the stability level's tick
    preview_dt: float = 0.01  # s, the preview controller's sample
    preview_time: float = 1.6  # s
    # (end 0.2: random 0.279 m/s; 0.05 with ``closing_ss_time``: 0.295 → 0.296)
    timing: gait.Timing = field(default_factory=lambda: gait.Timing(end_time=0.05))
    # turning 0.5 rad out / 0.3 in per step; the target is faced while farther than 0.4 m (side-stepping from 0.7 m
    # took up to 4 s at 0.06 m per step)
    limits: StepLimits = field(default_factory=lambda: StepLimits(max_forward=0.30, max_turn_out=0.50, max_turn_in=0.30,
                                                                  face_distance=0.4))
    pelvis_drop: float = 0.0  # m below the initial standing height
    pelvis_drop_time: float = 0.0  # s over which the pelvis is lowered to it from the start (0: at once)
    gravity_ff: bool = True
    dcm_gain: float = 0.5  # commanded CoM shift per m of DCM error (estimate − reference)
    dcm_feedback_max: float = 0.03  # m, the DCM feedback's shift of the commanded CoM is clipped here
    # the feedback's DCM gives back the CoM velocity that the centroidal angular momentum borrows (a fast swing leg),
    # as the catch's ``recover_momentum``, while no catch is under way (a catch and its quick steps use the plain
    # DCM): the plain DCM error of 0.45 m steps swings from +6–10 cm mid-swing to −4–8 cm at the landing, phase-locked,
    # and the feedback fought it every step. With the fast gait (stop 13, ``walk_notes.md``; random targets on the
    # table's seeds): 0.40 m steps 20/20 at 0.382 → 19/20 at 0.390 m/s, 0.45 m steps 17/20 at 0.350 → 20/20 at
    # 0.405; corrected during catches too: push front 3/10 (0.40 m), 6/10 (0.45 m)
    dcm_feedback_momentum: bool = False
    # capture-point step adjustment (push recovery): when the DCM error exceeds ``recover_threshold`` the CoM
    # reference restarts from the estimate, the swing (or next) step is re-aimed at where the DCM will be at its
    # touchdown (less the nominal offset), landing no later than ``recover_swing_left`` from now, and the steps
    # after it are re-planned with the shorter ``recover_ss_time``
    recover: bool = True
    recover_threshold: float = 0.075  # m, on the low-passed DCM error (normal walking stays below 0.055)
    recover_threshold_lateral: float | None = None  # m, the threshold across the walking direction (None: the same)
    recover_filter: float = 0.4  # the DCM error's low-pass weight per tick
    recover_swing_left: float = 0.25  # s (0.30: push from behind 3/10, 0.25 with 0.55 m reach: 6/10)
    recover_ss_time: float = 0.60  # s
    recover_ds_time: float = 0.15  # s
    # a double support that follows the DCM (None: off): at a touchdown the next swing lifts at most
    # ``recover_ds_land_time`` after it while the estimated DCM leads the landed sole along its heading by more than
    # ``recover_ds_land_lead`` (the DCM beyond the new stance foot: moving the ZMP over slowly lets it run on; the
    # lead is backward for a swing that moved back). With the fast gait G (``walk_notes.md``, pushes at speed) 0.0 m:
    # push sweeps back 26 → 45/54, front 33 → 36/54 (the lead's direction from the feet's order rather than the
    # swing's motion: back 40, front 32; a double support of 0.02 s after every catch pushed from behind: back 37,
    # front 32, with the steady gait back 45 → 16); table seeds random 20/20 at 0.335, pushes 10/10, incline, glass
    # 10/10, obstacles 8/10 (G 9/10), amputee 10/10, but partial autonomy 7/10 (G 10/10; at 0.0 m the nominal
    # landing's DCM offset, ≈ 4 cm ahead, already shortens every forward double support), held out: random 20–39
    # 20/20 at 0.335, push back / front / obstacles / incline 10–19 10/10 each; 0.02 m: back 43, front 34, random
    # 19/20 at 0.344, push front 9/10, obstacles 9/10, partial autonomy 9/10, the rest 10/10; 0.05 m: back 40, front
    # 33, obstacles 9/10, partial autonomy 10/10
    recover_ds_land_lead: float | None = None  # m
    recover_ds_land_time: float = 0.02  # s
    recover_ds_land_catch_only: bool = False  # only at the landings of a catch and the quick steps after it (with
    # the fast gait E and 0.02 m: push sweeps back 26 → 41/54, front 33 → 33, partial autonomy 0–9 9 → 10/10 (every
    # landing: 7/10), 10–19 9 → 7/10, push front 10 → 9/10, random 20/20 at 0.375 as E; 0.0 m: partial autonomy 8/10)
    recover_steps: int = 2  # steps after the re-aimed one that keep the short timing
    recover_blank: int = 1  # ticks after a foot's contact onset in which no step adjustment fires: the landing impact
    # makes the kinematic CoM velocity spike (1.16 m/s estimated for 0.6 true), faking a push (0: off; with
    # ``imu_fusion`` 0 gives every group's counts as 1, push back 0.369 against 0.371 m/s)
    recover_again_time: float | None = 0.25  # s: a re-aimed step is re-aimed again only while at least this long
    # remains to its landing (a second re-aim late in a fast swing asks more than the leg can do; None: any time)
    recover_max_turn: tuple | None = (0.40, 0.20)  # rad (out, in): those steps turn no more (None: as ``limits``)
    recover_clip_turn: bool = False  # ... nor the re-aimed step itself, from its stance foot (off: it keeps its
    # planned yaw; a catch inheriting a 1.3 rad turn drove the hip yaw onto its limit: with G, turns 0.8 / 0.5 and
    # the yaw windows below partial autonomy 0–19 16 → 18/20, random 20/20 at 0.375 either way)
    recover_max_forward: float | None = None  # m, the quick steps after a catch advance no more (None: as ``limits``;
    # the fast gait's 0.45 m steps at 0.40 m: pushed from behind at 3.1, 3.2, 3.5, 3.6 s (seeds 0–5) 3 → 8 of 24
    # caught, table seeds 0–19 push back 19 → 20/20, random targets 0–39 40/40 at 0.400 → 0.402; 0.30 m: 9 of 24,
    # push front 18 → 17/20)
    # external-impulse observer: the horizontal momentum change less the measured ground reaction's impulse over the
    # last ``recover_impulse_window`` s, J = m (ċ(t) − ċ(t − W)) − ∫ Σ_feet R_sole f_sole dt (trapezoid over the ticks),
    # is what pushed the robot from outside (walking: ≤ 41 N·s at 0.30 m steps, p99 19; a 66.7 N·s push reads 70–110).
    # While the observed impulse (above ``recover_impulse``) still grows, first seen at most ``recover_push_wait`` s
    # ago, the catch step waits: aimed mid-push it falls short of where the whole push takes the DCM (0: off, and the
    # observer with it)
    recover_push_wait: float = 0.08  # s (push sweep from behind 23 → 32/54, front 40 → 39/54)
    recover_impulse: float = 45.0  # N·s
    recover_impulse_window: float = 0.2  # s
    # the catch's DCM prediction ξ_T = u + (ξ − u) e^{ωT} about u moved this fraction of the way from the planned stance
    # ZMP to the stance sole's measured CoP (F/T, clipped to the sole): pushed, the stiff ankle holds the CoP at the
    # toe (or heel), so the DCM diverges about it, slower than about the sole centre (0: the planned ZMP)
    recover_cop_weight: float = 0.5
    # the catch's DCM gives back the CoM velocity that the centroidal angular momentum borrows (a fast swing leg):
    # ξ = c + (ċ + (L_y, −L_x) / (m h)) / ω, as the amputee's capture (``amputee_capture_momentum``)
    recover_momentum: bool = True
    recover_share: float = 0.9  # the catch foothold moves this share of the way from the planned one to ξ_T − b
    # speed terms (off by default; measured in ``walk_notes.md``, speed rounds 6–7): the trigger's DCM error on the
    # momentum-corrected DCM (the swing leg's borrowed CoM velocity given back, as the catch's ``recover_momentum``),
    # the catch's prediction ξ_T = u + (ξ − u) e^{κωT} with κ = ``recover_capture_omega``, a catch foothold moved
    # back along the stance heading until ξ_T leads it by at least ``recover_min_lead`` (0: off), and a blocked swing
    # that lands no later than planned (``swing_block_no_later``)
    recover_trigger_momentum: bool = False
    recover_capture_omega: float = 1.0
    recover_min_lead: float = 0.0  # m
    reach_forward: float = 0.55  # m, reachable foothold relative to the stance foot (its frame)
    reach_backward: float = 0.40
    reach_width_min: float = 0.17  # no leg crossing
    reach_width_max: float = 0.45
    ik_iterations: int = 2
    # base velocity: the pelvis IMU's accelerometer (integrated at the joint loop's rate: the loop calls
    # :meth:`imu_sample` between ticks, else the tick's one sample stands for the whole tick) fused with the legs'
    # kinematic velocity in a Kalman filter (:class:`.estimator.VelocityFusion`; False: kinematic only): q the
    # integrated acceleration's noise (m/s/√s), r the kinematic velocity's (m/s), ``imu_r_touchdown`` its noise for
    # ``imu_touchdown_ticks`` after a foot's contact onset, innovations beyond ``imu_gate`` σ dropped; each loaded
    # foot's kinematic velocity is a measurement, and with no loaded foot anchored the pelvis moves with the fused
    # velocity (a long catch step's feet both bouncing off the ground froze it: 0.15 m of DCM error at 0.9 m/s).
    # Its CoM velocity error 3–7 cm/s RMS → 0.8–2.2 cm/s, a landing's spike 0.39–0.57 m/s → 0.04–0.13 (offline,
    # table trials); push front / back, glass, obstacles faster or more often caught (``walk_notes.md``)
    imu_fusion: bool = True
    imu_q: float = 0.05  # (0.1: offline RMS errors ≈ 1.3× larger)
    imu_r: float = 0.1
    imu_r_touchdown: float = 0.3
    imu_gate: float = 3.0
    imu_touchdown_ticks: int = 2
    zmp_inward: float = 0.03  # m, single-support ZMP reference shifted from the sole centre toward the other foot
    zmp_forward: float = 0.0  # m, ... and forward
    leg_damping: tuple = (("HipYaw", 40.0), ("HipRoll", 150.0), ("HipPitch", 150.0), ("KneePitch", 70.0))  # N·m·s/rad
    early_touchdown: bool = True  # a swing foot's F/T contact late in the swing ends the step at once
    early_touchdown_phase: float = 0.9  # of the swing, from which a contact counts as the landing
    # a step turning in place (the foot moving less than ``short_step_travel``, turning more than ``short_step_turn``)
    # has no momentum to catch: its single support is ``short_step_ss_time`` (None: the nominal one; 0.5 s fell)
    short_step_ss_time: float | None = 0.55  # s
    short_step_travel: float = 0.25  # m
    # a step that travels farther but turns more than ``short_step_turn`` has at most this single support (None: the
    # nominal one; straight steps, and so the straight walks pushed, keep theirs)
    turn_step_ss_time: float | None = 0.65  # s (random 0.282 → 0.286 m/s; 0.60: 19/20)
    # the stop: a closing step (the one after the step that arrives) that would move its foot less than
    # ``final_skip_travel`` and turn it less than ``final_skip_turn`` is not taken; the robot stands on the feet as
    # they are (0: always taken; its full single support is ≈ 0.8 s of a trial)
    final_skip_travel: float = 0.22  # m (random 0.267 → 0.279 m/s; 0.26: 19/20)
    final_skip_turn: float = 0.1  # rad
    # the closing step (the one that brings the feet side by side at the target, not on an amputee) has this single
    # support (None: the nominal one): the plan brakes the CoM over the stance foot, no momentum is carried on.
    # Table seeds (with ``timing.end_time`` 0.05): random targets 0.289 → 0.296 m/s (seeds 20–39 0.281 → 0.289), the
    # other groups 10/10 as before, push sweeps 45 / 48 as before; 0.35 alone 0.295; the fast gait 0.375 → 0.382
    # (0.45 s 0.378, 0.40 s 0.379; seeds 20–39 0.358 → 0.371)
    closing_ss_time: float | None = 0.35  # s
    short_step_turn: float = 0.15  # rad
    # an early landing moves the rest of the timeline earlier, only for a step moving the foot at least this far
    # (a step turning in place keeps its timeline: shifting it each step grew a lateral CoM sway into falls)
    early_touchdown_shift_min_travel: float = 0.25  # m
    slope_max_forward: float | None = 0.15  # m, the step length limit from a stance sole on a planned slope, tilted
    # beyond ``sole_admittance_deadband`` (None: as on level ground; 0.30 m steps: incline 7/20, 0.12 or 0.20 fell more)
    # the slope's step limit also for a step planned before its stance sole conformed (planned at its touchdown, the
    # sole still level: a long step's toe blocked on the ramp's foot, a bouncing landing): until ``slope_limit_phase``
    # of its swing (None: off), a step whose stance sole is now believed tilted beyond ``slope_tilt`` and whose
    # foothold lies more than ``slope_max_forward`` ahead of it (stance frame) is shortened to that, its height on the
    # stance plane, and the steps after it re-planned; steps from such a sole take ``slope_ss_time`` (None: the
    # nominal). Measured with S = the T terms + 0.40 m steps + 0.65 s (``walk_notes.md``, incline): incline seeds 0–9
    # 6 → 10/10, 10–19 4 → 8/10 (phase 0.3 or 0.5 the same, 0.15 with the single support as well); with
    # ``slope_ss_time`` 0.70 s incline 0–29 30/30 (0.75 s: 19/20 on 0–19; the single support alone 10/20); beyond
    # 1.4° rather than 3° the toe on the glass plate's edge (2°) shortened glass walks: 6/10, seeds 10–19 7/10
    slope_limit_phase: float | None = None
    slope_ss_time: float | None = None  # s
    slope_tilt: float = 0.05  # rad (the ramp's soles read 4–6°, a toe on the glass plate's 2 mm edge 2°)
    # sole admittance (foot damping after Kajita et al. 2010, :meth:`_sole_admittance`): a loaded sole's commanded
    # tilt δ turns at δ̇ = F_z (p − clip(p, p_d ± band)) / D toward the measured moment (p, p_d: measured and planned
    # CoP, D = ``sole_admittance`` N·m·s/rad; 0: off), only growing, and never beyond the sole's measured tilt (level
    # inside ``sole_admittance_deadband``), so a toe landing on a ramp conforms while a heel strike or a toe-off on
    # level ground turns nothing; resting flat (CoP ``sole_follow_margin`` inside its edges) it moves toward its
    # measured tilt by ``sole_follow`` per tick (a foot straddling the ramp's foot, toe on the ramp); unloaded, the
    # tilt decays by ``sole_admittance_release`` per tick (measured counts: ``walk_notes.md``)
    sole_admittance: float = 30.0
    sole_admittance_band: float = 0.02  # m
    sole_admittance_deadband: float = 0.025  # rad (a stance sole on level ground reads 0.5–1°)
    sole_admittance_max: float = 0.15  # rad, per axis
    sole_admittance_load: float = 150.0  # N, below it the foot is unloaded
    sole_admittance_release: float = 0.8
    sole_follow: float = 0.8
    sole_follow_margin: float = 0.03  # m
    # the planner takes a stance sole's commanded attitude as its ground plane: the next foothold's height and
    # attitude, followed by the swing until its descent; the landed sole starts at the attitude it swung to (off: 0/20)
    sole_admittance_plan: bool = True
    sole_plan_height_tolerance: float = 0.02  # m, a swing's foothold height off the stance plane by more is re-planned
    # (1 cm: the odometry drift of long walks on level ground re-planned some swings, random targets 0.263 m/s)
    swing_block_force: float = 400.0  # N, horizontal F/T on a swinging foot taken as a blocked swing (0: off;
    # normal swings read up to ~190 N, a shin or toe shoving a 5 kg box 300–500 N)
    swing_block_land_time: float = 0.3  # s, a blocked swing lands this soon, where it is
    swing_block_no_later: bool = False  # ... but no later than planned (a fast catch swing's inertia reads > 400 N)
    # the test's force less this mass times the sole's planned horizontal acceleration (None: off): the F/T carries
    # the foot below it, and a fast catch swing reads > 400 N from that alone (a 0.5 m catch in 0.2 s). 4.0 kg is the
    # least-squares fit of the F/T's horizontal force on the planned acceleration over mid-swing ticks of three fast
    # random walks (3.98 kg; residual p99 272 → 191 N; the foot's subtree in the model 2.37 kg). With the fast gait
    # (stop 14, ``walk_notes.md``): push front 0–19 18 → 20/20, obstacles 16 → 17/20, push sweeps front 37 → 40/54,
    # back 36 → 36, random targets 0–59, partial autonomy 0–39, push back, glass, incline, amputee 0–19 as before
    swing_block_inertia: float | None = None  # kg
    # turning (measured with the fast gait G of ``walk_notes.md``, "Turning, round 9"): the pelvis yaw is the mean of
    # the feet's yaws, the swing foot's taken with its yaw turning over [m, 1 − m] of the swing, m =
    # ``pelvis_yaw_lift`` (None: the foot's own, the timing's ``lift_fraction``): the whole-body yaw acceleration, and
    # the stance hip yaw's torque, scale with 1 / (1 − 2m)² (steps turning the foot 1.2 rad saturated both hip yaws
    # and the torso yaw at 190 N·m, the measured hip yaw overshooting its command by 0.15 rad toward the toe-in
    # limit; m = 0: none saturate). G with turns 0.8 / 0.4 rad 17 → 18/20 (the two falls at the stop), 0.8 / 0.5
    # 20/20 at 0.371 m/s, but partial autonomy 6/10 (2/10 without)
    pelvis_yaw_lift: float | None = None
    swing_yaw_lift: float | None = None  # the swing foot's yaw turns over [m, 1 − m] of its swing (None: as its
    # horizontal motion, the timing's ``lift_fraction``); with ``pelvis_yaw_lift`` 0 and turns 0.8 / 0.5, m = 0:
    # random 19/20 at 0.376, partial autonomy 9/10 (6/10 without), held-out random 20–39 20/20 at 0.356
    # turning while walking: a plan made while the estimated CoM moves faster than ``turn_moving_speed`` turns each
    # step no more than ``turn_limits_moving`` (out, in rad; None: as ``limits``); from standing, ``limits`` (a target
    # behind is turned to on the spot). With the fast gait's 0.45 m steps (0.8 / 0.5 rad from standing): partial
    # autonomy seeds 0–19 15/20 → 18/20 at 0.25 m/s (0.15 m/s 20/20, 0.35 m/s 19/20; 0.6 / 0.4 rad 17/20), random
    # targets 0–39 40/40 at 0.400 (0.15 m/s 0.393, 0.35 m/s 39/40 at 0.402)
    turn_limits_moving: tuple | None = None
    turn_moving_speed: float = 0.25  # m/s
    # speeding up over steps: a planned step leads its stance foot (along its own heading) by at most the stance
    # foot's lead over the foot before it plus ``max_lead_increase`` (None: off); not the first step from standing
    # (its start's double support gets the CoM going) nor a plan with a fixed first step (a catch, a blocked swing,
    # the slope's limit). After a spot turn the first straight step of 0.45 m set off catch chains (a random target
    # 2.4 m at 130°: 3.4–7.0 s for 0.2 m). With the fast gait (stop 14, ``walk_notes.md``), 0.2 m: random targets
    # 0–19 / 20–39 / 40–59 at 0.414 / 0.391 / 0.426 → 0.408 / 0.404 / 0.43 m/s (all 20/20), partial autonomy 0–39
    # 34 → 40/40, push front / back, glass, incline, amputee 0–19 as before, obstacles 16/20 either way, push
    # sweeps back 34 → 36/54, front 35 → 37/54; 0.25 m: 0.416 / 0.401 (partial autonomy 39/40 before the
    # fixed-first-step exemption); 0.15 m, before it: 0.407 / 0.395; on every plan, the start's first step too:
    # 0.394 over 0–39
    max_lead_increase: float | None = None  # m
    # carrying a load (the walker's ``carrying``, its mass known or not) its steps are at most ``carry_max_forward``
    # (None: as ``limits``). The fast gait with the hands 0.45 m ahead, walks of 2.5 m: a known 5 kg fell in 1 of 5 at
    # 0.45 m steps (a sagittal catch chain running ahead), 20/20 at 0.40 m and at 0.35 m (seeds 0–19); an unmodelled
    # 3 kg (the DCM running ahead and outward as the plan slows for the stop) 8/20 at 0.45 m, 15/20 at 0.40 m,
    # 40/40 at 0.35 m (seeds 0–39); an unmodelled 4 kg 6/10 at 0.35 m
    carry_max_forward: float | None = None  # m
    swing_inertia_ff: float = 1.0  # swing leg feedforward M_leg q̈_d for the planned sole acceleration (0: off)
    swing_from_estimate: bool = True  # swing leg IK from the estimated pelvis pose
    measured_feet: bool = True  # re-anchor the footholds on the estimator's feet at each touchdown
    # an amputee (a leg whose contact is its stump, a point): the ZMP rests on the stump point in its stance, with
    # this slower timing (a long stance on the foot, whose ankle has the ZMP authority) and shorter steps
    amputee_timing: gait.Timing = field(default_factory=lambda: gait.Timing(
        ss_time=0.9, ds_time=0.3, start_time=0.6, end_time=0.3, swing_height=0.05))  # (0.8 s or 1.0 s: more falls;
    # start 1.0 s and end 0.6 s before the crab compensation; with it (and the opt-in stop), start 1.0 s / end 0.6 s
    # 7/10 / 5/10 of the table's 22 s walks arrive against 8/10; a 0.4 s start fell 6/10 at ≈ 2.7 s)
    amputee_max_forward: float = 0.14  # m (0.12 before the crab compensation; with it (and the opt-in stop)
    # 0.12 / 0.13 / 0.15 m 0 / 6 / 3 of 10 table walks arrive, 0 / 0 / 5 falls; 0.10 with a 1.2 s foot stance
    # before the 0.1 s double support onto the foot)
    amputee_width: float = 0.34  # m, nominal lateral distance between foot and stump (0.36: 7/10, 0.40: 1/10 of 22 s
    # runs without a fall with the capture; 0.26 fell sooner in the preview-planned gait; 0.32 before the roll gain
    # and the rolling ZMP)
    amputee_reach_width_min: float = 0.17  # m, a re-aimed step keeps at least this width
    # in the foot's single support the planned ZMP rolls from ``amputee_zmp_roll`` behind to as far ahead of a point
    # ``amputee_zmp_roll_centre`` ahead of the sole centre (toward the toe), so the CoM keeps moving over the long
    # stance instead of stopping on the foot (0, 0: held at the centre; 0.03 or more either way fell sooner)
    amputee_zmp_roll: float = 0.01  # m
    amputee_zmp_roll_centre: float = 0.01  # m
    amputee_roll_gain: float = 0.4  # the commanded pelvis rolls against the IMU's measured roll by this fraction of
    # it (the yielding hips let the pelvis roll 2-8 deg, the CoM going with it; 0: upright; also countering the
    # pitch fell sooner: 0.5 4/10, 1.0 0/10 of 22 s runs without a fall)
    amputee_stump_ss_time: float = 0.35  # s, single support on the stump (the foot swinging)
    # the double support after the foot's landing (None: the timing's): the ZMP reaches the foot, whose ankle then
    # governs the DCM, soon after the capture step lands, and the stump lifts sooner (with the 0.9 s foot stance and
    # 0.12 m steps 1 of 30 22 s runs fell, covering 3.2 m, against 10 of 30 and 1.7 m before; 0.05 or 0.12 s fell more)
    amputee_foot_ds_time: float | None = 0.1  # s
    amputee_stump_share: float = 0.2  # standing, the ZMP this far from the foot toward the stump
    # the step adjustment of the stump's swings (and, without ``amputee_capture``, of all steps) fires at this
    # low-passed DCM error (instead of ``recover_threshold``), its steps with ``amputee_recover_ss_time``
    # (0.025 m sagittal re-aimed nearly every step, with the symmetric gait's DCM offset, and fell within 8 s)
    amputee_recover_threshold: float = 0.075  # m, sagittal
    amputee_recover_threshold_lateral: float = 0.075  # m
    amputee_recover_ss_time: float = 0.70  # s
    # step-to-step capture on the stump: while the foot swings (the stump the only support, no ZMP authority) its
    # foothold is re-aimed every tick at ξ(T) − b, ξ(T) = u + (ξ − u) e^{ωT} the DCM that the stump's point u carries
    # it to by the landing, b the plan's own DCM offset from that foothold at its landing; the steps after it are
    # re-planned from it; straight ahead the walk starts with the stump's swing (the foot, with its ankle, supporting)
    amputee_capture: bool = True
    amputee_capture_stop: float = 0.08  # s before the landing after which the foothold stays
    # the capture's DCM takes the centroidal angular momentum L (joint-state belief and gyro) into account: on a point
    # contact only the momentum about the contact, L + m (c − p) × ċ, is driven by gravity alone, so the CoM velocity
    # that the swinging leg borrows is given back: ξ = c + (ċ + (L_y, −L_x) / (m h)) / ω
    amputee_capture_momentum: bool = True
    amputee_dcm_plan: bool = True  # the CoM reference follows the ZMP plan's exact DCM (the preview smooths the ZMP
    # off the stump point, where a point contact cannot put it)
    amputee_dcm_gain: float | None = 1.0  # the DCM feedback gain of an amputee walking (None: ``dcm_gain``; standing
    # it is ``dcm_gain``: 1.0 standing rocked the weight off the stump)
    # the capture predicts the DCM at the landing as u + (ξ − u) e^{κωT}: on the stump the measured DCM diverges
    # slower than the LIPM's about the contact point (1.6× sagittally, 2.0× laterally over the swing's last 0.24 s,
    # where e^{ωT} = 2.1), and the full e^{ωT} made footholds the foot chased and lost (counts: ``walk_notes.md``)
    amputee_capture_omega: float = 0.6
    # the double support onto the stump takes the ZMP this fraction of the way from the foot's stance ZMP to the
    # stump, jumping onto it at the lift (1: all the way; 0.5 removes most of the drift toward the stump but walks
    # 0.2 m less in 22 s)
    amputee_ds_reach: float = 1.0
    # the capture moves the foot this fraction of the way along the stump's heading from the planner's foothold to
    # the capture point (the whole way across it): the foot's long sole takes the rest in its 0.9 s stance
    amputee_capture_sagittal: float = 0.8
    # the approach (None: off): once the feet's midpoint is within ``amputee_approach`` of the target, the heading is
    # held at the bearing to the target then (turning on the stump near the target fell), the planner aims at the
    # target's projection on that heading's line, moved toward the target across it by at most
    # ``amputee_approach_lateral``, re-plans at every landing, and the stump's step beside the foot ends the walk (the
    # foot's ankle stops it); the planner's feet-together tolerance there is ``amputee_approach_arrive`` (the capture
    # places the foot: ±6 cm is not reached). Counts: ``paper/robustness/amputee_approach.md`` and ``walk_notes.md``
    amputee_approach: float | None = 1.3  # m (1.0 before the crab compensation; with it (and the opt-in stop) 1.0 m
    # 4/10 arrive, 1.2 m 7/10, 1.5 m 5/10, 0.8 m 0/10)
    amputee_approach_lateral: float = 0.2  # m
    amputee_approach_arrive: float | None = 0.09  # m (None: ``limits.arrive_distance``)
    amputee_start_stump: bool = True  # every amputee walk starts on the foot, the stump swinging first
    # crab compensation: the capture lands the foot inward, so the amputee walks at an angle γ to its heading, toward
    # the stump; the planned heading is the bearing to the target turned by the estimate of γ (the other way), which
    # starts at ``amputee_crab`` toward the foot's side and, at each of the foot's landings, moves the fraction
    # ``amputee_crab_gain`` toward the angle between the mean yaw and the feet's midpoint's travel since the previous
    # one (0, 0: off)
    amputee_crab: float = 0.0  # rad
    amputee_crab_gain: float = 0.3  # (0: 0/10 table walks arrive; with the stop below, 0.2 / 0.3 / 0.4: 17 / 24 /
    # 24 of 30 arrive, 3 / 2 / 3 falls; 0.3 without it 24 of 30, 1 fall)
    # the stop at the foot's landing (None: off): on the approach, a foot landing that leaves the resting point (the
    # ZMP's standing place, ``amputee_stump_share`` of the way to the stump, which the CoM and pelvis stand over)
    # within ``amputee_stop_radius`` of the target, the foot no more than ``amputee_stop_stagger`` ahead of or behind
    # the stump (its frame), ends the walk there: the ZMP goes to the resting point and the stump's closing step is
    # not taken (its 0.9 s swing and the double support before it); the approach still aims the feet's midpoint at
    # the target (aiming the resting point, the table 10/10 as well, but 40 s walks to (1, 0) / (2, 0) 2 / 3 of 10
    # arrive against 7 / 10: the approach begins at the start, and the walk drifted toward the stump and stepped in
    # place 0.2–0.4 m off), and standing, the walker counts as arrived while the resting point is within
    # ``amputee_stand_radius``
    # (kinematic velocity: 0.13 / 0.16 m 24 of 30 table walks arrive, 2 falls, as without it; with ``imu_fusion``
    # seeds 0–9 / 10–29 10/10 / 20/20, 0 falls, against 7/10 / 17/20 without the stop: it no longer steps in place
    # with the feet's midpoint 0.12–0.16 m short and the pelvis resting 0.1 m behind it)
    amputee_stop_radius: float | None = 0.13  # m
    amputee_stop_stagger: float = 0.15  # m
    amputee_stand_radius: float | None = 0.16  # m, standing, arrived within it (None: ``amputee_stop_radius``): the
    # approach's closing step, planned within ``amputee_approach_arrive`` of the target, lands a few cm off

    @classmethod
    def fast_gait(cls) -> "WalkParams":
        """The fast gait (``walk_notes.md``, speed rounds 11–13, stops 13–15): 0.45 m steps (0.35 m carrying a load,
        its mass known or not) with 0.65 s single support, speeding up by at most 0.2 m of lead per step after a
        turn, turns of 0.8 / 0.5 rad per step from standing (0.5 / 0.3 while walking) with the whole-body yaw spread
        over the swing, the DCM feedback on the momentum-corrected DCM outside catches, the momentum-corrected push
        trigger and its catch terms (quick steps after a catch at most 0.40 m), a double support that follows the DCM
        after a catch, a blocked-swing test that discounts the swing's own inertia, and the slope's in-swing step
        limit. Table seeds: every count met, random targets 20/20 at 0.408 m/s (defaults 0.296), glass 8/10,
        obstacles 8/10, the other groups 10/10. Fresh seeds: random targets 20–39 / 40–59 / 60–79 20/20 at 0.404 /
        0.43 / 0.408 m/s; partial autonomy 97/100 over seeds 0–99; seeds 10–39 of the 4 m walks: glass 27/30,
        obstacles 25/30, incline 28/30, push front, push back and amputee 30/30 each. Carrying (2.5 m, the palms
        0.45 m ahead): a known 5 kg 30/30 (seeds 0–19, 30–39), an unmodelled 3 kg 40/40 (0–39), an unmodelled 4 kg
        6/10.
        ``aihgm run walk`` walks it unless ``--gait steady`` (the defaults of this class, which catch the same push at
        more of nine phases, seeds 0–5: 45/54 from behind and 48/54 from the front, against 36 and 40)."""
        p = cls()
        return replace(p, recover_trigger_momentum=True, recover_min_lead=0.10, swing_block_no_later=True,
                       recover_capture_omega=0.8, limits=replace(p.limits, max_forward=0.45, max_turn_out=0.8,
                                                                 max_turn_in=0.5),
                       dcm_feedback_momentum=True, turn_limits_moving=(0.5, 0.3), recover_max_forward=0.40,
                       timing=replace(p.timing, ss_time=0.65), slope_limit_phase=0.3, slope_ss_time=0.70,
                       pelvis_yaw_lift=0.0, swing_yaw_lift=0.0, recover_clip_turn=True,
                       recover_ds_land_lead=0.02, recover_ds_land_catch_only=True, max_lead_increase=0.2,
                       carry_max_forward=0.35, swing_block_inertia=4.0)
