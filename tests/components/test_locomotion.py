"""The walking controller's pieces: footstep plan geometry, LIPM/DCM plan, swing, leg IK, base estimator."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.components.locomotion import com_plan as cp
from aihgm.components.locomotion.footsteps import Foothold, StepLimits, next_footstep, plan_footsteps, rot, wrap
from aihgm.components.locomotion.leg_ik import SIDES, LegIK, RobotKinematics, yaw_matrix
from aihgm.body import JOINT_NAMES

LIM = StepLimits()
START = (Foothold("left", 0.0, 0.13, 0.0), Foothold("right", 0.0, -0.13, 0.0))


def _check_plan(steps, start, target, heading=None):
    feet = {"left": start[0], "right": start[1]}
    for step in steps:
        stance = feet["right" if step.side == "left" else "left"]
        rel = rot(stance.yaw).T @ (step.xy - stance.xy)
        sgn = 1.0 if step.side == "left" else -1.0
        assert sgn * rel[1] >= 0.18, "feet cross or come too close (turning shortens the offset seen from the stance foot)"
        assert sgn * rel[1] <= LIM.width + 2 * LIM.max_lateral + 1e-9
        slack = LIM.width * np.sin(LIM.max_turn_out)  # a turned foot sits ahead/behind by its offset
        assert -LIM.max_backward - slack <= rel[0] <= LIM.max_forward + slack
        turn = wrap(step.yaw - stance.yaw)
        assert abs(turn) <= max(LIM.max_turn_out, LIM.max_turn_in) + 1e-9
        feet[step.side] = step
    a, b = steps[-1], steps[-2]
    mid = (a.xy + b.xy) / 2
    assert np.hypot(*(mid - target)) < 2 * LIM.arrive_distance
    assert abs(wrap(a.yaw - b.yaw)) < 1e-6 + LIM.arrive_heading * 2  # side by side at the end
    if heading is not None:
        assert abs(wrap(a.yaw - heading)) < 2 * LIM.arrive_heading
    return steps


@pytest.mark.parametrize("target,heading", [((2.0, 0.0), None), ((0.0, 2.0), None), ((-1.5, -1.0), None),
                                            ((1.0, 0.5), np.pi / 2), ((0.3, 0.0), None)])
def test_footstep_plan_reaches_target_without_crossing(target, heading):
    steps = plan_footsteps(*START, np.array(target), heading)
    _check_plan(steps, START, np.array(target), heading)


def test_footstep_plan_straight_uses_long_steps():
    steps = plan_footsteps(*START, np.array([3.0, 0.0]))
    adv = [steps[i + 1].x - steps[i].x for i in range(len(steps) - 3)]
    assert np.median(adv) == pytest.approx(LIM.max_forward, abs=1e-6)
    assert steps[0].side == "right"  # straight ahead: right foot first


def test_lipm_step_matches_numerical_integration():
    w, c0, v0, z0, zr = 3.1, np.array([0.05, -0.02]), np.array([0.3, 0.1]), np.array([0.1, 0.0]), np.array([0.2, -0.1])

    def f(t, s):
        z = z0 + zr * t
        return np.concatenate([s[2:], w**2 * (s[:2] - z)])

    ref = solve_ivp(f, (0, 0.4), np.concatenate([c0, v0]), rtol=1e-10, atol=1e-12).y[:, -1]
    c, v = cp.lipm_step(c0, v0, z0, w, 0.4, zr)
    np.testing.assert_allclose(np.concatenate([c, v]), ref, atol=1e-7)


def test_dcm_prediction_agrees_with_lipm():
    w, c0, v0, z = 3.0, np.array([0.0, 0.1]), np.array([0.4, -0.2]), np.array([0.05, 0.12])
    c, v = cp.lipm_step(c0, v0, z, w, 0.3)
    np.testing.assert_allclose(cp.dcm(c, v, w), cp.dcm_at(cp.dcm(c0, v0, w), z, w, 0.3), atol=1e-12)


def test_capture_steps_give_a_periodic_gait():
    """Stepping at u = ξ(T) − b from the consistent start reproduces step length L and width W exactly."""
    w, T, L, W = 3.1, 0.55, 0.3, 0.26
    u = np.array([0.0, W / 2])  # left stance
    b_next = cp.dcm_offset(L, W, w, T, side_sign=-1.0)  # next stance: right
    xi = cp.dcm_start_of_step(u, u + np.array([L, -W]), b_next, w, T)
    side = -1.0
    for _ in range(6):
        b = cp.dcm_offset(L, W, w, T, side_sign=side)
        u_next = cp.capture_footstep(xi, u, w, T, b)
        np.testing.assert_allclose(u_next - u, [L, side * W], atol=1e-9)
        xi = cp.dcm_at(xi, u, w, T)
        u, side = u_next, -side


def test_clip_to_polygon():
    square = cp.convex_hull(np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]]))
    assert len(square) == 4
    np.testing.assert_allclose(cp.clip_to_polygon(np.array([0.3, 0.4]), square), [0.3, 0.4])
    np.testing.assert_allclose(cp.clip_to_polygon(np.array([2.0, 0.5]), square), [1.0, 0.5])
    np.testing.assert_allclose(cp.clip_to_polygon(np.array([-1.0, -1.0]), square), [0.0, 0.0])


@pytest.fixture(scope="module")
def kin():
    return RobotKinematics(JOINT_NAMES)


def test_leg_ik_round_trip_and_limits(kin):
    rng = np.random.default_rng(0)
    ik = LegIK(kin, iterations=25)
    q_nom = np.array([NOMINAL_POSE[n] for n in JOINT_NAMES])
    pelvis, R = np.array([0.0, 0.0, 1.05]), np.eye(3)
    for _ in range(5):
        q_true = q_nom.copy()
        for s in SIDES:
            idx = np.array([JOINT_NAMES.index(s + j) for j in ("HipYaw", "HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll")])
            q_true[idx] += rng.uniform(-0.15, 0.15, 6)
        full = kin.configuration(pelvis, R, q_true, out=kin.q.copy())
        soles = ik.sole_poses(full)
        ik.seed(q_nom)
        q = ik.solve(pelvis, R, soles, q_nom)
        got = ik.sole_poses()
        for s in SIDES:
            np.testing.assert_allclose(got[s][0], soles[s][0], atol=1e-5)
            np.testing.assert_allclose(got[s][1], soles[s][1], atol=1e-5)
        full_q = kin.configuration(pelvis, R, q, out=kin.q.copy())
        assert np.all(full_q[7:] >= kin.lower[7:] - 1e-12) and np.all(full_q[7:] <= kin.upper[7:] + 1e-12)


def test_leg_ik_clips_unreachable_targets_to_limits(kin):
    ik = LegIK(kin, iterations=20)
    q_nom = np.array([NOMINAL_POSE[n] for n in JOINT_NAMES])
    ik.seed(q_nom)
    far = {"left": (np.array([0.0, 0.1, -0.5]), yaw_matrix(0.0)), "right": (np.array([0.0, -0.1, 0.0]), yaw_matrix(0.0))}
    q = ik.solve(np.array([0.0, 0.0, 1.05]), np.eye(3), far, q_nom)
    full = kin.configuration(np.zeros(3), np.eye(3), q, out=kin.q.copy())
    assert np.all(full[7:] >= kin.lower[7:] - 1e-12) and np.all(full[7:] <= kin.upper[7:] + 1e-12)
    assert np.all(np.isfinite(q))


def test_estimator_tracks_ground_truth_while_standing():
    from aihgm.components.impedance import default_gains, impedance_torque
    from aihgm.components.locomotion.estimator import BaseEstimator
    from aihgm.sim.simulator import Simulator
    from aihgm.worlds import build_world

    sim = Simulator(build_world("flat", ["push=20,from=back,at=0.3"]), seed=0, encoder_noise=1e-3)
    kin = RobotKinematics(sim.joints)
    est = BaseEstimator(kin)
    gains = default_gains(sim.joints)
    q_set = np.array([NOMINAL_POSE[n] for n in sim.joints])
    est.initialise(sim.sense(), (0.0, 0.0))
    errors, verrors = [], []
    prev = sim.data.subtree_com[1].copy()
    for k in range(500):
        prop = sim.sense()
        if k % 20 == 0:
            st = est.update(prop)
            com = sim.data.subtree_com[1].copy()
            errors.append(np.linalg.norm(st.pelvis - sim.pelvis_position()))
            errors.append(np.linalg.norm(st.com - com))
        sim.step(impedance_torque(q_set, prop.q, prop.dq, gains.kp, gains.kd, sim.effort))
    assert max(errors) < 0.01


def test_velocity_fusion_converges_to_a_constant_velocity_under_noise_and_rejects_a_kinematic_spike():
    from aihgm.components.locomotion.estimator import VelocityFusion

    rng = np.random.default_rng(0)
    v_true, r = np.array([0.5, -0.2, 0.0]), 0.05
    f = VelocityFusion(q=0.05, gate=3.0)
    errors = []
    for k in range(300):  # 12 s at 25 Hz: the accelerometer integrates to nothing (±5 mm/s noise per tick)
        f.predict(rng.normal(0.0, 0.005, 3), 0.04)
        f.correct(v_true + rng.normal(0.0, r, 3), r)
        errors.append(np.linalg.norm(f.v - v_true))
    assert np.mean(errors[-100:]) < 0.5 * r * np.sqrt(3)  # well inside the measurements' own noise
    before = f.v.copy()
    f.predict(np.zeros(3), 0.04)
    taken = f.correct(v_true + np.array([0.6, 0.0, 0.0]), r)  # a landing's kinematic spike: dropped
    assert not taken and np.array_equal(f.v, before)
    f.predict(np.array([0.3, 0.0, 0.0]), 0.04)  # a push the accelerometer feels: followed at once
    f.correct(v_true + rng.normal(0.0, r, 3), r)  # (the legs lag)
    assert f.v[0] - v_true[0] > 0.25


def test_fused_velocity_follows_a_push_better_than_kinematics_alone():
    """Standing pushed: the accelerometer (proper acceleration, IMU frame, sampled at 500 Hz) fused with the legs'
    kinematic velocity tracks the simulator's pelvis velocity closer than the kinematic velocity does. Measured with the
    sensors' declared noise and bias (the IMU's accelerometer biased by about 0.02 m/s²): mean error 8.2 against
    14.8 mm/s (with exact sensors it was under half)."""
    from aihgm.components.impedance import default_gains, impedance_torque
    from aihgm.components.locomotion.estimator import BaseEstimator, VelocityFusion
    from aihgm.sim.simulator import Simulator
    from aihgm.worlds import build_world

    sim = Simulator(build_world("flat", ["push=40,from=back,at=0.3"]), seed=0, encoder_noise=1e-3)
    kin = RobotKinematics(sim.joints)
    est = BaseEstimator(kin, fusion=VelocityFusion(q=0.05))
    gains = default_gains(sim.joints)
    q_set = np.array([NOMINAL_POSE[n] for n in sim.joints])
    est.initialise(sim.sense(), (0.0, 0.0))
    fused, kinematic = [], []
    for k in range(1, 600):
        prop = sim.sense()
        if k % 20 == 0:
            st = est.update(prop)
            true = sim.data.qvel[:3]  # the pelvis' world velocity
            fused.append(np.linalg.norm(st.velocity - true))
            kinematic.append(np.linalg.norm(est.kinematic_velocity - true))
        else:
            est.imu_sample(prop.pelvis_accelerometer, prop.pelvis_orientation, sim.dt)
        sim.step(impedance_torque(q_set, prop.q, prop.dq, gains.kp, gains.kd, sim.effort))
    fused, kinematic = fused[5:], kinematic[5:]  # (after the first 0.2 s: the start pose settling)
    assert max(fused) < 0.03 and np.mean(fused) < 0.7 * np.mean(kinematic)


# -- the ZMP-preview walker's pieces ------------------------------------------------------------------------------
from aihgm.components.locomotion import gait  # noqa: E402
from aihgm.components.locomotion.preview import DCMPlanTracker, PreviewController, cart_table  # noqa: E402
from aihgm.components.locomotion.wbik import WholeBodyIK  # noqa: E402


def test_preview_controller_tracks_a_stepping_zmp_reference():
    """The cart-table ZMP follows a piecewise-linear reference (double supports of 0.15 s) and the CoM ends on it."""
    dt, zc = 0.01, 0.9
    pc = PreviewController(dt, zc, preview_time=1.6)
    steps = [gait.Step("left", np.zeros(4), np.zeros(4), np.array([0.3 * k, 0.1 * (-1) ** k]), 2.2 + 0.85 * k,
                       2.2 + 0.85 * k + 0.7) for k in range(6)]
    knots = gait.zmp_knots(1.7, np.zeros(2), steps, np.array([1.5, 0.0]), 0.4)  # held at 0 before t = 1.7 s
    times = dt * np.arange(1, 1200 + pc.horizon + 1)
    ref = gait.sample(knots, times)
    err = []
    for k in range(1200):
        pc.advance(ref[k:])
        err.append(np.linalg.norm(pc.zmp - ref[k]))
    # measured: 2.6 cm at the corners of the ramps, ~1 cm lag while advancing (the law has no integral action)
    assert max(err) < 0.03 and np.mean(err) < 0.015
    np.testing.assert_allclose(pc.com, [1.5, 0.0], atol=1e-3)
    A, B, C = cart_table(dt, zc)
    assert C[0, 2] == pytest.approx(-zc / 9.81)


def test_dcm_plan_tracker_puts_its_zmp_exactly_on_the_plan_and_ends_on_it():
    """The amputee's CoM reference: its ZMP is the planned one at every sample (a point contact allows no other),
    while its CoM stays bounded and comes to rest over the final ZMP."""
    dt, zc = 0.01, 0.9
    tracker = DCMPlanTracker(dt, zc, preview_time=1.6)
    steps = [gait.Step("left", np.zeros(4), np.zeros(4), np.array([0.1 * k, 0.15 * (-1) ** k]), 2.2 + 1.5 * k,
                       2.2 + 1.5 * k + 1.2) for k in range(4)]
    knots = gait.zmp_knots(1.7, np.zeros(2), steps, np.array([0.35, 0.0]), 0.6)
    ref = gait.sample(knots, dt * np.arange(1, 1200 + tracker.horizon + 1))
    path = []
    for k in range(1200):
        path.append(tracker.advance(ref[k:]))
        np.testing.assert_allclose(tracker.zmp, ref[k], atol=1e-9)
    path = np.array(path)
    assert np.all(np.abs(path[:, 1]) < 0.15)  # the CoM sways between the footholds, not beyond them
    np.testing.assert_allclose(tracker.com, [0.35, 0.0], atol=1e-3)


def test_zmp_knots_hold_the_stance_foot_and_end_between_the_feet():
    st = gait.Step("right", np.zeros(4), np.array([0.3, -0.1, 0.0, 0.0]), np.array([0.0, 0.1]), 1.0, 1.7)
    knots = gait.zmp_knots(0.5, np.zeros(2), [st], np.array([0.15, 0.0]), 0.4)
    z = gait.sample(knots, np.array([0.5, 0.75, 1.0, 1.35, 1.7, 1.9, 2.1, 50.0]))
    np.testing.assert_allclose(z[0], [0, 0])
    np.testing.assert_allclose(z[1], [0, 0.05])  # halfway through the weight shift
    np.testing.assert_allclose(z[2:5], [[0, 0.1]] * 3)  # held on the stance foot through the single support
    np.testing.assert_allclose(z[6:], [[0.15, 0.0]] * 2)


def test_zmp_knots_stop_the_double_support_short_and_jump_onto_the_stance_at_the_lift():
    st = gait.Step("right", np.zeros(4), np.array([0.3, -0.1, 0.0, 0.0]), np.array([0.0, 0.1]), 1.0, 1.7,
                   ds_end=np.array([0.0, 0.05]))
    knots = gait.zmp_knots(0.5, np.zeros(2), [st], np.array([0.15, 0.0]), 0.4)
    z = gait.sample(knots, np.array([0.5, 0.75, 1.0 - 1e-3, 1.0, 1.35]))
    np.testing.assert_allclose(z[1], [0, 0.025], atol=1e-4)  # halfway to where the double support stops
    np.testing.assert_allclose(z[2], [0, 0.05])
    np.testing.assert_allclose(z[3:], [[0, 0.1]] * 2)  # on the stance from the lift on


def test_swing_pose_leaves_and_lands_vertically_at_its_footholds():
    st = gait.Step("left", np.array([0.0, 0.1, 0.0, 0.0]), np.array([0.3, 0.12, 0.02, 0.3]), np.zeros(2), 1.0, 1.7)
    a, b = gait.swing_pose(st, 1.0, 0.08), gait.swing_pose(st, 1.7, 0.08)
    np.testing.assert_allclose(a, st.start, atol=1e-12)
    np.testing.assert_allclose(b, st.end, atol=1e-12)
    early = gait.swing_pose(st, 1.0 + 0.1 * 0.7, 0.08)
    np.testing.assert_allclose(early[[0, 1, 3]], st.start[[0, 1, 3]], atol=1e-12)  # lifting: no horizontal motion
    assert early[2] > 0.0
    mid = gait.swing_pose(st, 1.35, 0.08)
    assert mid[2] == pytest.approx(0.02 + 0.08)


def test_whole_body_ik_puts_the_real_com_and_soles_on_their_targets(kin):
    """Targets from a perturbed configuration (computed by Pinocchio's forward kinematics) are reached again."""
    import pinocchio as pin

    rng = np.random.default_rng(3)
    q_nom = np.array([NOMINAL_POSE[n] for n in JOINT_NAMES])
    legs = [i for i, n in enumerate(JOINT_NAMES) if any(n.endswith(j) for j in ("HipYaw", "HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll"))]
    fixed = np.array([i for i in range(len(JOINT_NAMES)) if i not in legs])
    m, d = kin.model, kin.data
    for _ in range(3):
        q_true = q_nom.copy()
        q_true[legs] += rng.uniform(-0.1, 0.1, len(legs))
        R_true = pin.rpy.rpyToMatrix(0.0, 0.0, rng.uniform(-0.5, 0.5))
        full = kin.configuration(np.array([0.1, -0.05, 1.04]), R_true, q_true, out=pin.neutral(m))
        pin.framesForwardKinematics(m, d, full)
        soles = {s: (d.oMf[kin.sole[s]].translation.copy(), d.oMf[kin.sole[s]].rotation.copy()) for s in SIDES}
        com = pin.centerOfMass(m, d, full).copy()
        ik = WholeBodyIK(kin, iterations=30)
        ik.seed(np.array([0.0, 0.0, 1.05]), np.eye(3), q_nom)
        q = ik.solve(com[:2], 1.04, R_true, soles, q_nom, fixed)
        sol = kin.configuration(*ik.pelvis, q, out=pin.neutral(m))
        pin.framesForwardKinematics(m, d, sol)
        for s in SIDES:
            np.testing.assert_allclose(d.oMf[kin.sole[s]].translation, soles[s][0], atol=1e-5)
            np.testing.assert_allclose(d.oMf[kin.sole[s]].rotation, soles[s][1], atol=1e-5)
        np.testing.assert_allclose(pin.centerOfMass(m, d, sol)[:2], com[:2], atol=1e-5)
        np.testing.assert_allclose(q[fixed], q_nom[fixed])


# -- push recovery, touchdown handling, terrain (issue 6, second round) ---------------------------------------


def test_retarget_keeps_the_swing_continuous_and_lands_on_the_new_foothold():
    st = gait.Step("left", np.array([0.0, 0.1, 0.0, 0.0]), np.array([0.3, 0.1, 0.0, 0.0]), np.zeros(2), 1.0, 1.7)
    t = 1.3
    new = gait.retarget(st, t, np.array([0.5, 0.2, 0.0, 0.1]), 1.6, 0.07)
    h = 1e-3
    before = gait.swing_pose(st, t, 0.07)
    np.testing.assert_allclose(gait.swing_pose(new, t, 0.07), before, atol=1e-9)  # position continuous
    v_old = (gait.swing_pose(st, t + h, 0.07) - gait.swing_pose(st, t - h, 0.07)) / (2 * h)
    v_new = (gait.swing_pose(new, t + h, 0.07) - gait.swing_pose(new, t, 0.07)) / h
    np.testing.assert_allclose(v_new[:2], v_old[:2], atol=0.02)  # horizontal velocity continuous
    np.testing.assert_allclose(gait.swing_pose(new, 1.6, 0.07), [0.5, 0.2, 0.0, 0.1], atol=1e-9)
    # before lift-off only the foothold and the landing time change
    early = gait.retarget(st, 0.9, np.array([0.4, 0.1, 0.0, 0.0]), 1.5, 0.07)
    assert early.t_lift == st.t_lift and not early.airborne


def _tuned(p, **changes):
    """``p`` with ``changes``: a group's name with a dict of its fields (``catch={"share": 1.0}``), or a top-level
    field with its value."""
    from dataclasses import replace

    return replace(p, **{k: replace(getattr(p, k), **v) if isinstance(v, dict) else v for k, v in changes.items()})


def _walker_in_single_support(push_velocity=(0.0, 0.0), **params):
    """A walker mid-way through its first single support, its estimated CoM velocity offset by ``push_velocity``;
    the catch's DCM about the planned ZMP (no F/T CoP term) unless ``params`` say otherwise."""
    from types import SimpleNamespace

    from aihgm.components.locomotion import WalkingController, WalkParams

    params = {**params, "catch": {"cop_weight": 0.0, **params.get("catch", {})}}
    w = WalkingController(tuple(JOINT_NAMES), _tuned(WalkParams(), **params))
    prop = SimpleNamespace(q=np.array([NOMINAL_POSE[n] for n in JOINT_NAMES]), dq=np.zeros(len(JOINT_NAMES)),
                           pelvis_orientation=np.array([1.0, 0, 0, 0]), pelvis_gyro=np.zeros(3),
                           pelvis_accelerometer=np.array([0.0, 0.0, 9.81]),
                           foot_force={s: np.array([0.0, 0.0, -680.0]) for s in SIDES})
    w.initialise(prop, w.est.initialise(prop, w.start[:2]))
    w.set_target(3.0, 0.0)
    w.plan.begin_walking()
    step = w.steps[0]
    w.time = step.t_lift + 0.2
    w.plan.pc.reset(step.stance + np.array([0.0, 0.03 if step.side == "right" else -0.03]))
    st = SimpleNamespace(com=np.array([*w.plan.pc.x[0], 1.0]), com_velocity=np.array([*push_velocity, 0.0]))
    return w, step, st, prop


def test_capture_step_moves_the_foothold_with_the_dcm_and_keeps_the_legs_apart():
    """u = ξ_T − b: a DCM error Δv/ω at the re-aim moves the foothold by ``catch.share`` · Δv/ω · e^{ωT}, T the
    time to touchdown."""
    w0, step0, st0, prop = _walker_in_single_support()
    om = np.sqrt(9.81 / w0.plan.com_height)
    w0.catch.recover(prop, st0, om)
    calm = w0.steps[0].end[:2].copy()
    w, step, st, _ = _walker_in_single_support(push_velocity=(0.3, 0.0))
    w.catch.recover(prop, st, om)
    pushed = w.steps[0]
    T = pushed.t_land - w.time
    assert T <= w.p.catch.swing_left + 1e-9  # the recovery step lands sooner
    stance = w.feet[other_side(pushed.side)]
    shift = rot(stance[3]).T @ (pushed.end[:2] - calm)  # in the stance foot's frame (where the clipping acts)
    expected = rot(stance[3]).T @ np.array([w.p.catch.share * 0.3 / om * np.exp(om * T), 0.0])  # carried to touchdown
    assert shift[0] == pytest.approx(expected[0], rel=1e-6) and shift[0] > 0.1  # the foothold moves by exactly that
    local = rot(stance[3]).T @ (pushed.end[:2] - stance[:2])
    sgn = 1.0 if pushed.side == "left" else -1.0
    assert sgn * local[1] >= w.p.catch.reach_width_min - 1e-9 and local[0] <= w.p.catch.reach_forward + 1e-9
    # a large error is clipped to what the leg reaches
    w2, _, st2, _ = _walker_in_single_support(push_velocity=(3.0, -3.0))
    w2.catch.recover(prop, st2, om)
    s2 = w2.steps[0]
    local2 = rot(stance[3]).T @ (s2.end[:2] - w2.feet[other_side(s2.side)][:2])
    assert local2[0] == pytest.approx(w2.p.catch.reach_forward)


def other_side(side):
    return "right" if side == "left" else "left"


def test_catch_step_diverges_about_the_measured_cop():
    """With ``catch.cop_weight`` k the catch's DCM diverges about u + k (p − u), p the stance sole's measured CoP:
    a CoP Δ ahead of the planned ZMP moves the catch foothold back by share · k Δ (e^{ωT} − 1)."""
    from types import SimpleNamespace

    from aihgm.body.valkyrie_table import SOLE_DEPTH
    from aihgm.components.locomotion.sole import SOLE_CENTRE_X

    footholds = {}
    for k in (0.0, 0.5):
        w, step, st, prop = _walker_in_single_support(push_velocity=(0.3, 0.0), catch={"cop_weight": k})
        stance = other_side(step.side)
        f = np.array([0.0, 0.0, -1300.0])
        planned = np.asarray(step.stance, float)  # the planned stance ZMP (held over the single support here)
        toe = rot(w.feet[stance][3]).T @ (planned - w.feet[stance][:2]) + [0.08, 0.0]  # 8 cm ahead of it
        px, py = toe[0] + SOLE_CENTRE_X, toe[1]
        prop.foot_torque = {stance: np.cross([px, py, -SOLE_DEPTH], f)}
        prop.foot_force = {stance: f}
        st.load = {stance: 1300.0}
        st.soles = {stance: (np.array([*w.feet[stance][:2], 0.0]), yaw_matrix(w.feet[stance][3]))}
        om = np.sqrt(9.81 / w.plan.com_height)
        w.catch.recover(prop, st, om)
        footholds[k] = (w.steps[0].end[:2], w.steps[0].t_land - w.time, rot(w.feet[stance][3]))
    (calm, T, R), (cop, _, _) = footholds[0.0], footholds[0.5]
    back = (R.T @ (calm - cop))[0]
    assert back == pytest.approx(w.p.catch.share * 0.5 * 0.08 * (np.exp(om * T) - 1.0), rel=1e-3) and back > 0.01


def test_tilt_matrix_puts_the_sole_normal_on_the_ground_normal():
    from aihgm.components.locomotion.planner import tilt_matrix

    n = np.array([-np.sin(0.087), 0.0, np.cos(0.087)])
    R = tilt_matrix(n)
    np.testing.assert_allclose(R[:, 2], n, atol=1e-12)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(tilt_matrix([0, 0, 1.0]), np.eye(3))


class _WalkLoop:
    """A walker in the simulator's 500 Hz joint loop (``step``: one physics step; the walker ticks every
    ``ticks`` of them and integrates the pelvis IMU in between), as the walk task runs it."""

    def __init__(self, seed=0, perturbations=(), params=None):
        from aihgm.components.locomotion import WalkingController, WalkParams
        from aihgm.sim.simulator import Simulator
        from aihgm.worlds import build_world

        world = build_world("flat", list(perturbations))
        self.sim = Simulator(world, seed=seed)
        self.walker = WalkingController(self.sim.joints, params or WalkParams(), start=world.start)
        self.ticks = int(round(self.walker.p.period / self.sim.dt))
        self.k, self.cmd = 0, None

    def step(self) -> None:
        sim, w = self.sim, self.walker
        if self.k % self.ticks == 0:
            prop = sim.sense()
            self.cmd, q, dq = w.update(prop), prop.q, prop.dq
        else:
            q, dq = sim.sense_joints()
            if w.fuses_imu:
                w.imu_sample(*sim.sense_pelvis_imu(), sim.dt)
        sim.step(self.cmd.torque(q, dq, (self.k % self.ticks + 1) * sim.dt, sim.effort))
        self.k += 1


# -- the amputee's stump (issue 6, third round) ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def amputee():
    from aihgm.sim.simulator import Simulator
    from aihgm.worlds import build_world

    sim = Simulator(build_world("flat", ["amputate=right"]), seed=0)
    return sim, RobotKinematics(sim.joints)


def test_amputee_model_drops_the_foot_mass_and_puts_the_stump_under_the_ankle(amputee):
    """Pinocchio's model of the amputee weighs what MuJoCo's does, and its stump contact point is STUMP_RADIUS
    straight below the ankle-pitch joint, where the shank capsule touches a floor."""
    import mujoco
    import pinocchio as pin
    from aihgm.components.locomotion.leg_ik import STUMP_RADIUS

    sim, kin = amputee
    assert kin.amputated == ("right",)
    assert kin.mass == pytest.approx(mujoco.mj_getTotalmass(sim.model), abs=1e-6)
    assert RobotKinematics(JOINT_NAMES).mass - kin.mass == pytest.approx(2.27, abs=0.2)
    R = sim.data.body("pelvis").xmat.reshape(3, 3)
    full = kin.configuration(sim.data.body("pelvis").xpos, R, sim.sense().q, out=pin.neutral(kin.model))
    pin.computeJointJacobians(kin.model, kin.data, full)
    pin.updateFramePlacements(kin.model, kin.data)
    ankle = sim.data.body("rightAnklePitchLink").xpos
    np.testing.assert_allclose(kin.contact_point(kin.data, "right"), ankle - [0.0, 0.0, STUMP_RADIUS], atol=2e-3)
    # the contact Jacobian is that of the body point at the contact: a finite difference of that point agrees
    J = kin.contact_jacobian(kin.data, "right")
    dv = np.zeros(kin.model.nv)
    dv[kin.model.joints[kin.model.getJointId("rightKneePitch")].idx_v] = 1e-6
    M_before = kin.data.oMf[kin.contact["right"]].copy()
    point_local = M_before.actInv(kin.contact_point(kin.data, "right"))
    q2 = pin.integrate(kin.model, full, dv)
    pin.framesForwardKinematics(kin.model, kin.data, q2)
    moved = kin.data.oMf[kin.contact["right"]].act(point_local)
    np.testing.assert_allclose((moved - M_before.act(point_local)) / 1e-6, J @ (dv / 1e-6), atol=1e-4)


def test_estimator_infers_the_stump_load_and_contact_from_the_foot_sensor(amputee):
    """No F/T on the stump: its load is the weight the foot does not carry; it touches down only where kinematics
    (from the anchored foot) put it on the ground."""
    from types import SimpleNamespace
    from aihgm.components.locomotion.estimator import BaseEstimator

    sim, kin = amputee
    est = BaseEstimator(kin)
    prop = sim.sense()
    weight = kin.mass * 9.81
    fake = SimpleNamespace(**{**prop.__dict__, "foot_force": {"left": np.array([0.0, 0.0, -0.3 * weight])}})
    assert est.loads(fake)["right"] == pytest.approx(0.7 * weight)
    st = est.initialise(fake)
    assert st.contact["left"] and not st.contact["right"]  # the start pose holds the stump 4 cm up
    assert st.soles["right"][0][2] > 0.03


def test_amputee_stands_on_foot_and_stump():
    """From the start pose (the stump in the air) the walker puts the stump down, detects it and stands on foot and
    stump, with the stump carrying weight, for 6 s."""

    run = _WalkLoop(1, ["amputate=right"])
    sim, walker = run.sim, run.walker
    loads = []
    for k in range(int(6.0 / sim.dt)):
        run.step()
        assert sim.pelvis_position()[2] > 0.95 and sim.pelvis_tilt() < np.deg2rad(10.0)
        if sim.time > 2.0 and k % 20 == 0:
            loads.append(walker.state.load["right"])
            assert walker.state.contact["right"] and walker.state.contact["left"]
    assert 100.0 < np.mean(loads) < 0.6 * walker.kin.mass * 9.81
    assert walker.feet["right"][2] == pytest.approx(0.0, abs=0.02)


def test_amputee_foot_double_support_is_its_own_and_only_after_the_foot_lands():
    """``amputee.foot_ds_time`` is the gap between the foot's landing and the stump's lift in the amputee's plan; the
    stump's landing is still followed by the timing's double support."""
    from aihgm.components.locomotion import WalkParams

    run = _WalkLoop(0, ["amputate=right"], params=_tuned(WalkParams(), amputee={"foot_ds_time": 0.1}))
    walker = run.walker
    walker.set_target(4.0, 0.0)
    while walker.mode != "walk":
        run.step()
    steps, ds = walker.steps, walker.p.timing.ds_time
    assert len(steps) > 4 and ds != pytest.approx(0.1)
    for a, b in zip(steps, steps[1:]):
        gap = b.t_lift - a.t_land
        assert gap == pytest.approx(0.1 if a.side == "left" else ds)


def test_estimator_rolls_the_stump_anchor_with_the_shank():
    """A stump that rolls (the shank turning about its sphere's centre on the ground) moves its contact point by
    dθ × r ẑ: the anchored contact follows the rolling, so the pelvis estimate stays where it was."""
    from types import SimpleNamespace
    from aihgm.components.locomotion.estimator import BaseEstimator
    from aihgm.components.locomotion.leg_ik import STUMP_RADIUS

    joints = tuple(n for n in JOINT_NAMES if n != "rightAnkleRoll")
    kin = RobotKinematics(joints)
    est = BaseEstimator(kin)
    q = np.array([NOMINAL_POSE[n] for n in joints])
    foot = {"left": np.array([0.0, 0.0, -400.0])}
    prop = SimpleNamespace(q=q, dq=np.zeros(len(q)), pelvis_orientation=np.array([1.0, 0.0, 0.0, 0.0]),
                           pelvis_gyro=np.zeros(3), foot_force=foot)
    est.initialise(prop)
    est.contact["right"], est.anchors["right"] = True, None
    first = est.update(prop)
    anchor = first.anchors["right"].copy()
    q2 = q.copy()
    q2[joints.index("rightKneePitch")] += 0.1  # the shank pitches by 0.1 rad about y
    second = est.update(SimpleNamespace(**{**prop.__dict__, "q": q2}))
    assert second.anchors["right"][0] - anchor[0] == pytest.approx(0.1 * STUMP_RADIUS, rel=0.05)


def test_a_recovery_step_on_a_slope_lands_on_the_stance_foot_ground_plane():
    """On a slope the re-aimed foothold's height follows the stance foot's ground plane (not the old foothold's)."""
    w, step, st, prop = _walker_in_single_support(push_velocity=(-0.3, 0.0))
    stance = other_side(step.side)
    th = np.deg2rad(5.0)
    w.plan.normal[stance] = np.array([-np.sin(th), 0.0, np.cos(th)])
    om = np.sqrt(9.81 / w.plan.com_height)
    w.catch.recover(prop, st, om)
    new = w.steps[0].end
    f = w.feet[stance]
    assert new[2] == pytest.approx(f[2] + np.tan(th) * (new[0] - f[0]))
    assert new[0] < f[0]  # stepped back, down the slope: below the stance foot
    assert new[2] < f[2]


def test_sole_cop_inverts_the_ankle_wrench_of_a_ground_force():
    """A ground force f at (p_x, p_y) on the sole, ``SOLE_DEPTH`` below the ankle F/T frame, reads τ = r × f there."""
    from aihgm.body.valkyrie_table import SOLE_DEPTH
    from aihgm.components.locomotion.sole import SOLE_CENTRE_X, sole_cop

    f = np.array([40.0, -25.0, 900.0])
    for px, py in ((0.15, 0.05), (-0.08, -0.06)):
        torque = np.cross([px, py, -SOLE_DEPTH], f)
        assert sole_cop(f, torque) == pytest.approx([px - SOLE_CENTRE_X, py])
        assert sole_cop(-f, -torque) == pytest.approx([px - SOLE_CENTRE_X, py])  # either sign convention


def test_sole_admittance_turns_a_sole_onto_a_ramp_but_not_on_level_ground():
    """A loaded sole whose CoP sits at its toe turns its toe up, but only as far as its measured tilt: a sole on a
    5° ramp (measured toe-up) conforms, one on level ground (a toe-off) stays level; resting flat (CoP inside the
    sole) it follows its measured tilt with ``sole.follow``."""
    from types import SimpleNamespace

    from aihgm.body.valkyrie_table import SOLE_DEPTH
    from aihgm.components.locomotion.sole import SOLE_CENTRE_X
    from aihgm.components.locomotion.leg_ik import rpy_matrix

    walkers = {follow: _walker_in_single_support(sole={"follow": follow}) for follow in (0.0, 0.8)}
    th = np.deg2rad(5.0)

    def tick(pitch, cop_x, follow):
        w, step, _, _ = walkers[follow]
        stance = other_side(step.side)
        f = np.array([0.0, 0.0, -1000.0])
        torque = np.cross([cop_x + SOLE_CENTRE_X, 0.0, -SOLE_DEPTH], f)
        R = yaw_matrix(w.feet[stance][3]) @ rpy_matrix(0.0, pitch, 0.0)
        st = SimpleNamespace(contact={stance: True, step.side: False}, load={stance: 1000.0, step.side: 0.0},
                             soles={stance: (w.feet[stance][:3], R), step.side: (w.feet[step.side][:3], np.eye(3))})
        prop = SimpleNamespace(foot_force={s: f for s in SIDES}, foot_torque={s: torque for s in SIDES})
        w.commander.sole_admittance(prop, st, step)
        return w.plan.sole_tilt[stance].copy()

    for _ in range(10):  # toe on the ramp: the sole turns toe-up (negative pitch), no further than the ramp
        tilt = tick(-th, 0.15, 0.0)
    assert -th - 1e-9 <= tilt[1] < -0.5 * th and tilt[0] == 0.0
    w, step, _, _ = walkers[0.0]
    w.plan.sole_tilt[other_side(step.side)][:] = 0.0
    for _ in range(10):  # toe-off on level ground (the sole measured toe-down): nothing turns
        tilt = tick(0.1, 0.15, 0.0)
    assert np.allclose(tilt, 0.0)
    for _ in range(10):  # level within the deadband, CoP inside: nothing either, even following
        tilt = tick(-0.02, 0.0, 0.8)
    assert np.allclose(tilt, 0.0)
    for _ in range(10):  # resting flat on a ramp (CoP inside the sole): follows its measured tilt
        tilt = tick(-th, 0.0, 0.8)
    assert tilt[1] == pytest.approx(-th, abs=1e-4)


def test_external_impulse_is_the_momentum_change_the_ground_reaction_does_not_explain():
    from aihgm.components.locomotion.impulse import external_impulse

    m, dt = 137.0, 0.04
    times = dt * np.arange(6)
    # the gait's own sway: the ground reaction makes all of the momentum change, nothing comes from outside
    force = np.stack([300.0 * np.sin(5 * times), -120.0 * np.cos(5 * times)], axis=1)
    velocity = np.stack([0.3 - 300.0 / (5 * m) * (np.cos(5 * times) - 1), -120.0 / (5 * m) * np.sin(5 * times)], axis=1)
    assert np.allclose(external_impulse(m, velocity, force, dt), 0.0, atol=1.5)  # trapezoid error only
    # a push of 66.7 N·s within the window, no ground reaction to explain it
    pushed = velocity + np.outer(times >= 0.1, [66.7 / m, 0.0])
    assert np.allclose(external_impulse(m, pushed, force, dt), [66.7, 0.0], atol=1.5)


def test_impulse_observer_sees_a_push_grow_and_only_a_push():
    from aihgm.components.locomotion.impulse import ImpulseObserver

    m, dt = 137.0, 0.04
    obs = ImpulseObserver(m, dt, window=0.2, threshold=45.0)
    v = np.zeros(2)
    growing = []
    for k in range(30):
        t = k * dt
        force = np.array([200.0 * np.sin(5 * t), 0.0])  # the gait's sway, all of it from the ground
        v = v + dt * force / m
        if 0.4 <= t < 0.52:  # 66.7 N·s from outside over 0.12 s
            v = v + np.array([66.7 / m / 3, 0.0])
        obs.update(t, v, force)
        growing.append(obs.growing(t, wait=0.08))
    assert not any(growing[:10])  # before the push: nothing, whatever the sway
    assert any(growing[10:13])  # while it grows
    assert not any(growing[15:])  # later than the wait after it was first seen
    assert obs.impulse[0] == pytest.approx(0.0, abs=10.0)  # the window has passed the push


@pytest.mark.parametrize("sink, snapped", [(0.01, True), (0.05, False)])
def test_estimator_lands_the_foot_on_its_old_ground_after_the_stump_alone_carried_it(sink, snapped):
    """A stump sinks under load, so the height it hands on to the foot landing after it is off by the sink; the
    foot's new anchor takes the height of the ground the foot last stood on where that is within ``ground_snap``
    (no ratchet cycle by cycle), and keeps its kinematic height beyond it (a real step)."""
    from types import SimpleNamespace
    from aihgm.components.locomotion.estimator import BaseEstimator

    joints = tuple(n for n in JOINT_NAMES if n != "rightAnkleRoll")
    est = BaseEstimator(RobotKinematics(joints))
    q = np.array([NOMINAL_POSE[n] for n in joints])
    prop = SimpleNamespace(q=q, dq=np.zeros(len(q)), pelvis_orientation=np.array([1.0, 0.0, 0.0, 0.0]),
                           pelvis_gyro=np.zeros(3), foot_force={"left": np.array([0.0, 0.0, -400.0])})
    ground = est.initialise(prop).anchors["left"][2]
    est.contact["right"], est.anchors["right"] = True, None  # the stump down
    est.update(prop)
    lifted = SimpleNamespace(**{**prop.__dict__, "foot_force": {"left": np.zeros(3)}})
    assert est.update(lifted).anchors["left"] is None  # the stump alone
    est.anchors["right"][2] += sink  # the stump's point has sunk: the estimate from it is too high
    landed = est.update(prop).anchors["left"][2]
    assert landed == pytest.approx(ground if snapped else ground + sink, abs=1e-9)


def test_amputee_approach_holds_the_heading_and_aims_on_its_line():
    """Within ``amputee.approach`` of the target the amputee's heading is held at the bearing to the target, and the
    planner aims at the target's projection on that heading's line, moved across toward it by at most
    ``amputee.approach_lateral``; farther away it aims at the target itself."""
    from aihgm.components.locomotion.footsteps import Foothold, StepLimits

    run = _WalkLoop(0, ["amputate=right"])
    w = run.walker
    run.step()  # the walker initialises on its first tick
    lim, p = StepLimits(), w.p
    mid = w.plan.midpoint()
    w.set_target(*(mid + [3.0, 0.0]))
    stance = Foothold("left", *w.feet["left"][:2], 0.0)
    assert w.plan.goal(stance, lim)[0] == pytest.approx(w.target) and w.plan.approach.yaw is None  # far: the target
    w.set_target(*(mid + [0.6, 0.8 * p.amputee.approach]))  # within reach, off to the side
    goal, heading, lim_goal = w.plan.goal(stance, lim)
    bearing = np.arctan2(0.8 * p.amputee.approach, 0.6)
    assert heading == pytest.approx(bearing) and lim_goal.arrive_distance == p.amputee.approach_arrive
    held = bearing + 0.6  # the robot has drifted: the held heading's line passes the target by
    w.plan.approach.yaw = held
    goal, heading, _ = w.plan.goal(stance, lim)
    assert heading == held  # held, not re-aimed
    centre = stance.xy + np.array([0.0, -lim.width / 2])  # the centre lies toward the swing (right) side
    e, n = np.array([np.cos(held), np.sin(held)]), np.array([-np.sin(held), np.cos(held)])
    across = n @ (w.target - centre)
    assert abs(across) > p.amputee.approach_lateral  # so the goal's offset is clipped
    assert n @ (goal - centre) == pytest.approx(np.sign(across) * p.amputee.approach_lateral)
    assert e @ (goal - centre) == pytest.approx(e @ (w.target - centre))


def test_amputee_crab_estimate_turns_the_planned_heading_toward_the_foot():
    """``amputee.crab_gain``: at the foot's landing the crab estimate moves that fraction toward the angle between the
    mean yaw and the feet's midpoint's travel since the foot's previous landing (clipped to 0 … 0.6 rad toward the
    stump); far from the target the planner faces the target turned by it about the step's centre, and on the
    approach it measures the target along and across the walking direction (the held heading turned back by it)."""
    from aihgm.components.locomotion.footsteps import Foothold, StepLimits

    run = _WalkLoop(0, ["amputate=right"])
    w = run.walker
    run.step()  # the walker initialises on its first tick
    p, lim = w.p, StepLimits(width=0.34)
    assert w.plan.approach.crab == 0.0 and p.amputee.crab_gain > 0
    yaw, gamma = 0.3, 0.4  # facing 0.3 rad, the midpoint travels 0.4 rad right of that (toward the right stump)
    feet = {s: w.feet[s].copy() for s in ("left", "right")}
    for s in feet:
        feet[s][3] = yaw
    w.plan.feet = {s: f.copy() for s, f in feet.items()}
    w.plan.approach.update_crab(w.plan.midpoint(), w.plan.mean_yaw())  # the first landing only records the midpoint
    assert w.plan.approach.crab == 0.0
    travel = 0.25 * np.array([np.cos(yaw - gamma), np.sin(yaw - gamma)])
    for s in w.feet:
        w.feet[s][:2] += travel
    w.plan.approach.update_crab(w.plan.midpoint(), w.plan.mean_yaw())
    assert w.plan.approach.crab == pytest.approx(p.amputee.crab_gain * gamma)
    for s in w.feet:  # travel 1 rad right of the yaw (a catch step): the measurement is clipped at 0.6
        w.feet[s][:2] += 0.25 * np.array([np.cos(yaw - 1.0), np.sin(yaw - 1.0)])
    crab = w.plan.approach.crab
    w.plan.approach.update_crab(w.plan.midpoint(), w.plan.mean_yaw())
    assert w.plan.approach.crab == pytest.approx(crab + p.amputee.crab_gain * (0.6 - crab))
    # far: the target turned by the estimate about the centre, so the bearing is γ left of the target's
    w.plan.approach.crab = gamma
    mid = w.plan.midpoint()
    w.set_target(*(mid + [3.0, 0.0]))
    stance = Foothold("left", *w.feet["left"][:2], 0.0)
    centre = stance.xy + np.array([0.0, -lim.width / 2])
    goal = w.plan.goal(stance, lim)[0]
    assert np.hypot(*(goal - centre)) == pytest.approx(np.hypot(*(w.target - centre)))
    bearing = lambda q: np.arctan2(*(q - centre)[::-1])  # noqa: E731
    assert bearing(goal) == pytest.approx(bearing(w.target) + gamma)
    # the approach: the heading held at the bearing plus γ; the target lies straight along the walking direction m
    w.set_target(*(mid + [0.8, 0.0]))
    goal, heading, _ = w.plan.goal(stance, lim)
    assert heading == pytest.approx(np.arctan2(*(w.target - mid)[::-1]) + gamma)
    e, n = np.array([np.cos(heading), np.sin(heading)]), np.array([-np.sin(heading), np.cos(heading)])
    m = np.array([np.cos(heading - gamma), np.sin(heading - gamma)])
    g = w.target - centre
    assert e @ (goal - centre) == pytest.approx(m @ g)
    assert n @ (goal - centre) == pytest.approx(np.clip(np.array([-m[1], m[0]]) @ g, -p.amputee.approach_lateral,
                                                        p.amputee.approach_lateral))


def test_amputee_stop_on_the_resting_point():
    """``amputee.stop_radius``: on the approach the walk may end when the resting point (``amputee.stump_share``
    of the way from the foot to the stump) is within the radius of the target and the feet are within
    ``amputee.stop_stagger`` of side by side; standing, the walker counts as arrived within ``amputee.stand_radius``."""
    from aihgm.components.locomotion import WalkParams

    run = _WalkLoop(0, ["amputate=right"], params=_tuned(WalkParams(), amputee={"stop_radius": 0.13,
                                                                                 "stand_radius": 0.16}))
    w = run.walker
    run.step()
    p = w.p
    feet = {"left": np.array([1.0, 0.17, 0.0, 0.0]), "right": np.array([1.0, -0.17, 0.0, 0.0])}
    w.plan.feet = {s: f.copy() for s, f in feet.items()}
    rest = feet["left"][:2] + p.amputee.stump_share * (feet["right"][:2] - feet["left"][:2])
    w.set_target(*(rest + [0.12, 0.0]))
    assert not w.plan.rest_near(feet)  # not on the approach yet
    w.plan.approach.yaw = 0.0
    assert w.plan.rest_near(feet)
    w.set_target(*(rest + [0.14, 0.0]))
    assert not w.plan.rest_near(feet)  # beyond the stop radius ...
    assert not w.plan.wants_to_walk()  # ... but within the standing one
    w.set_target(*(rest + [0.17, 0.0]))
    assert w.plan.wants_to_walk()
    staggered = {s: f.copy() for s, f in feet.items()}
    staggered["right"][0] += p.amputee.stop_stagger + 0.05  # the stump well ahead of the foot
    w.set_target(*(feet["left"][:2] + p.amputee.stump_share * (staggered["right"][:2] - feet["left"][:2])))
    assert not w.plan.rest_near(staggered)


def test_catch_prediction_scales_the_divergence_by_kappa_and_keeps_the_minimum_lead():
    """ξ_T = u + (ξ − u) e^{κωT} (``catch.capture_omega`` κ), and with ``catch.min_lead`` d the catch foothold lies
    at least d behind ξ_T along the stance heading."""
    predicted = {}
    for kappa in (1.0, 0.8):
        w, step, st, prop = _walker_in_single_support(push_velocity=(0.3, 0.0), catch={"capture_omega": kappa,
                                                                             "min_lead": 0.10})
        om = np.sqrt(9.81 / w.plan.com_height)
        w.catch.recover(prop, st, om)
        rec, new = w.last_recovery, w.steps[0]
        xi_T = rec["u"] + (rec["xi"] - rec["u"]) * np.exp(kappa * om * rec["T"])
        assert rec["xi_T"] == pytest.approx(xi_T, abs=5e-3)
        stance = w.feet[other_side(new.side)]
        e = rot(stance[3])[:, 0]
        assert e @ (rec["xi_T"] - new.end[:2]) >= 0.10 - 2e-3  # ξ_T leads the foothold by at least d
        assert (rot(stance[3]).T @ (new.end[:2] - stance[:2]))[0] < w.p.catch.reach_forward  # (not clipped by the reach)
        predicted[kappa] = e @ rec["xi_T"]
    assert predicted[0.8] < predicted[1.0] - 0.01  # a slower divergence predicted: the foot lands less far ahead


def test_slope_limit_shortens_a_step_planned_on_level_ground_once_its_stance_sole_tilts():
    """``slope.limit_phase``: early in a swing planned on a level sole, the stance sole now believed on a 5° ramp,
    the foothold comes back to ``slope.max_forward`` ahead of it, on its plane; level, or later in the swing, nothing
    changes."""
    th = np.deg2rad(5.0)
    results = {}
    for case, (tilted, phase) in {"ramp": (True, 0.1), "level": (False, 0.1), "late": (True, 0.5)}.items():
        w, step, st, prop = _walker_in_single_support(slope={"limit_phase": 0.3})
        stance = other_side(step.side)
        w.time = step.t_lift + phase * (step.t_land - step.t_lift)
        st.contact = {stance: True}
        if tilted:
            w.plan.normal[stance] = np.array([-np.sin(th), 0.0, np.cos(th)])
        before = step.end.copy()
        w.plan.limit_on_slope(st)
        f = w.feet[stance]
        results[case] = (w.steps[0].end, before, f, w.slope_limits)
    end, before, f, count = results["ramp"]
    local = rot(f[3]).T @ (end[:2] - f[:2])
    assert (rot(f[3]).T @ (before[:2] - f[:2]))[0] > 0.25  # planned as a long step
    assert local[0] == pytest.approx(0.15) and count == 1  # ``slope.max_forward``
    assert end[2] == pytest.approx(f[2] + np.tan(th) * (end[0] - f[0]))  # on the stance sole's plane, up the ramp
    for case in ("level", "late"):
        end, before, _, count = results[case]
        assert np.allclose(end, before) and count == 0


def test_double_support_after_a_landing_follows_the_dcm():
    """``catch.ds_land_lead``: a landing with the DCM ahead of the landed sole lifts the next swing within
    ``catch.ds_land_time``; with the DCM behind it, or (``catch.ds_land_catch_only``) a landing that is not a
    catch's, the next lift keeps its planned time."""
    lifts = {}
    for v, catch_only in ((0.3, False), (2.0, False), (2.0, True)):
        w, step, st, prop = _walker_in_single_support(push_velocity=(v, 0.0), catch={"ds_land_lead": 0.0,
                                                                             "ds_land_catch_only": catch_only})
        w.plan.state = st
        w.feet[step.side] = step.end.copy()  # it has landed where planned
        w.time = step.t_land
        w.steps.pop(0)
        planned = w.steps[0].t_lift
        lifts[v, catch_only] = (w.catch.lift_after_landing(step), planned, w.time)
    lift, planned, now = lifts[0.3, False]
    assert lift == planned > now + 0.1  # the DCM behind the new stance foot: the double support as planned
    lift, planned, now = lifts[2.0, False]
    assert lift == pytest.approx(now + 0.02) and planned > now + 0.1
    lift, planned, now = lifts[2.0, True]
    assert lift == planned  # ``catch.ds_land_catch_only``: a nominal step's landing (no catch) keeps its timing


def test_pelvis_and_swing_yaw_windows_spread_the_turn_over_the_swing():
    """``swing_yaw``/``yaw_fraction``: with m = 0 the yaw starts turning at the lift (where the foot's own yaw, over
    [0.15, 0.85], has not), reaches the same end, and its peak rate is 0.7 × the foot's; None keeps the foot's."""
    st = gait.Step("left", np.array([0.0, 0.13, 0.0, 0.0]), np.array([0.1, 0.2, 0.0, 1.3]), np.zeros(2), 1.0, 1.55)
    ts = np.linspace(1.0, 1.55, 1101)
    foot = np.array([gait.swing_pose(st, t, 0.07)[3] for t in ts])
    same = np.array([gait.swing_pose(st, t, 0.07, 0.15, None)[3] for t in ts])
    spread = np.array([gait.swing_yaw(st, t, 0.0) for t in ts])
    np.testing.assert_array_equal(foot, same)
    np.testing.assert_allclose(np.array([gait.swing_yaw(st, t, 0.15) for t in ts]), foot, atol=1e-12)
    np.testing.assert_allclose(np.array([gait.swing_pose(st, t, 0.07, 0.15, 0.0)[3] for t in ts]), spread, atol=1e-12)
    assert spread[0] == pytest.approx(0.0) and spread[-1] == pytest.approx(1.3)
    k = np.searchsorted(ts, 1.0 + 0.1 * 0.55)
    assert foot[k] == pytest.approx(0.0) and spread[k] > 0.01
    assert np.max(np.diff(spread)) == pytest.approx(0.7 * np.max(np.diff(foot)), rel=0.02)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_recover_clip_turn_bounds_the_catch_steps_own_turn(direction):
    """``catch.clip_turn``: the re-aimed step turns from its stance foot at most ``catch.max_turn`` (out toward the
    swing side, in toward the stance); off, it keeps its planned yaw."""
    yaws = {}
    for clip in (False, True):
        w, step, st, prop = _walker_in_single_support(push_velocity=(0.3, 0.0), catch={"clip_turn": clip})
        stance = w.feet[other_side(step.side)]
        sgn = 1.0 if step.side == "left" else -1.0
        w.steps[0].end[3] = stance[3] + direction * sgn * 1.0
        w.catch.recover(prop, st, np.sqrt(9.81 / w.plan.com_height))
        yaws[clip] = wrap(w.steps[0].end[3] - stance[3])
    assert yaws[False] == pytest.approx(direction * sgn * 1.0)
    assert yaws[True] == pytest.approx(direction * sgn * (0.40 if direction > 0 else 0.20))


@pytest.mark.parametrize("closing", [0.35, None])
def test_the_closing_step_has_its_own_single_support(closing):
    """``planner.closing_ss_time``: the step that brings the feet side by side at the target swings in that time; the steps
    before it keep the nominal single support (None: the closing step too)."""
    w, _, _, prop = _walker_in_single_support(planner={"closing_ss_time": closing})
    w.initialise(prop, w.est.initialise(prop, w.start[:2]))  # standing again, walking to a nearer target
    w.set_target(1.5, 0.0)
    w.plan.begin_walking()
    ss = [round(s.t_land - s.t_lift, 6) for s in w.steps]
    nominal = w.p.timing.ss_time
    assert w.plan.final_planned and len(ss) >= 4
    assert np.hypot(*(w.steps[-1].end[:2] - w.steps[-2].end[:2])) == pytest.approx(w.p.limits.width, abs=0.02)
    assert ss[-1] == pytest.approx(nominal if closing is None else closing)
    assert all(t == pytest.approx(nominal) for t in ss[1:-1])  # (the first step may be a short turning one)


@pytest.mark.parametrize("speed", [0.0, 0.4])
def test_a_plan_made_while_walking_turns_less(speed):
    """``planner.turn_limits_moving``: planned while the estimated CoM moves faster than ``planner.turn_moving_speed``, every step
    of a turn toward a target behind turns its foot at most the moving limit; from standing, ``limits``."""
    from types import SimpleNamespace

    w, _, _, prop = _walker_in_single_support(planner={"turn_limits_moving": (0.2, 0.1)})
    w.initialise(prop, w.est.initialise(prop, w.start[:2]))
    w.set_target(-2.0, 0.3)  # behind, a little to the left
    w.plan.state = SimpleNamespace(com_velocity=np.array([speed, 0.0, 0.0]))  # the estimate's CoM velocity
    w.plan.begin_walking()
    stance = {s: w.feet[s][3] for s in SIDES}
    turns = []
    for step in w.steps[:6]:  # each foot's yaw relative to the stance foot's when it swings
        turns.append(abs(wrap(step.end[3] - stance[other_side(step.side)])))
        stance[step.side] = step.end[3]
    limit = 0.2 if speed > w.p.planner.turn_moving_speed else w.p.limits.max_turn_out
    assert max(turns) == pytest.approx(limit, abs=1e-6)


def test_the_feedback_reads_the_momentum_corrected_dcm_only_while_no_catch_is_under_way():
    """``commander.dcm_feedback_momentum``: ξ + (L_y, −L_x) / (m h ω) while walking calmly; during a catch (and its quick
    steps) the plain ξ = c + ċ/ω; off: the plain ξ always."""
    w, _, st, _ = _walker_in_single_support(push_velocity=(0.2, 0.0), commander={"dcm_feedback_momentum": True})
    om = np.sqrt(9.81 / w.plan.com_height)
    L = np.array([1.0, 8.0, 0.0])
    w.est.angular_momentum = lambda: L
    plain = st.com[:2] + st.com_velocity[:2] / om
    corrected = plain + np.array([L[1], -L[0]]) / (w.kin.mass * w.plan.com_height * om)
    np.testing.assert_allclose(w.commander.feedback_dcm(st, om), corrected)
    w.plan.quick_left = 2  # the quick steps after a catch
    np.testing.assert_allclose(w.commander.feedback_dcm(st, om), plain)
    w.plan.quick_left, w.catch.recovering = 0, True
    np.testing.assert_allclose(w.commander.feedback_dcm(st, om), plain)
    off, _, st_off, _ = _walker_in_single_support(push_velocity=(0.2, 0.0))
    off.est.angular_momentum = lambda: L
    np.testing.assert_allclose(off.commander.feedback_dcm(st_off, om), plain)


@pytest.mark.parametrize("short", [None, 0.12])
def test_the_quick_steps_after_a_catch_step_no_longer_than_recover_max_forward(short):
    """``catch.max_forward``: the ``catch.steps`` steps re-planned after a catch advance the walking centre (half
    the width beside the stance foot) at most that far; the steps after them (and every step, with None) up to
    ``limits.max_forward``."""
    w, _, st, prop = _walker_in_single_support(push_velocity=(0.3, 0.0), catch={"max_forward": short})
    w.catch.recover(prop, st, np.sqrt(9.81 / w.plan.com_height))
    feet = {s: w.feet[s] for s in SIDES}
    feet[w.steps[0].side] = w.steps[0].end  # the catch step itself
    ahead = []
    for step in w.steps[1:w.p.catch.steps + 3]:
        stance, sgn, half = feet[other_side(step.side)], (1.0 if step.side == "left" else -1.0), w.p.limits.width / 2
        centre = stance[:2] + rot(stance[3]) @ np.array([0.0, sgn * half])
        new_centre = step.end[:2] - rot(step.end[3]) @ np.array([0.0, sgn * half])
        ahead.append(float((rot(step.end[3]).T @ (new_centre - centre))[0]))
        feet[step.side] = step.end
    quick, later = ahead[:w.p.catch.steps], ahead[w.p.catch.steps:]
    longest = w.p.limits.max_forward
    assert max(quick) == pytest.approx(longest if short is None else short, abs=1e-6)
    assert max(later) == pytest.approx(longest, abs=1e-6)


def test_the_walk_speeds_up_over_steps_by_max_lead_increase_after_a_spot_turn_not_from_standing():
    """``planner.max_lead_increase``: re-planned while walking with the feet side by side (as after a spot turn), each step
    leads its stance foot by at most the stance foot's lead plus the increase, up to ``limits.max_forward``; the
    first step from standing takes the full length."""
    from aihgm.components.locomotion import WalkParams
    from aihgm.components.locomotion.planner import GaitPlanner

    lim = replace(WalkParams().limits, max_forward=0.45)
    w, _, _, _ = _walker_in_single_support(planner={"max_lead_increase": 0.1}, limits=lim)

    def leads():
        feet = {s: w.feet[s] for s in SIDES}
        out = []
        for step in w.steps[:6]:
            feet[step.side] = step.end
            out.append(GaitPlanner.lead(feet, step.side))
        return out

    assert leads()[0] > 0.4  # from standing (the helper's plan): the full length
    for s, y in (("left", 0.13), ("right", -0.13)):  # the feet side by side, facing the target
        w.feet[s][:2], w.feet[s][3] = (0.0, y), 0.0
    w.plan.mode = "walk"
    zmp_now = gait.sample(w.plan.knots, np.array([w.time]))[0]
    w.plan.plan("left", w.time + 0.1, zmp_now, w.time)
    np.testing.assert_allclose(leads(), [0.1, 0.2, 0.3, 0.4, 0.45, 0.45], atol=1e-6)


def test_carrying_a_load_known_or_not_the_steps_are_at_most_carry_max_forward():
    """``carrying.max_forward``: a walker carrying a load (a payload it models, or ``carrying`` one it does not) plans
    with that step length limit; with empty hands, ``limits``."""
    from aihgm.components.locomotion import WalkingController, WalkParams

    p = WalkParams.fast_gait()
    known = WalkingController(tuple(JOINT_NAMES), p, payload_kg=5.0)
    unmodelled = WalkingController(tuple(JOINT_NAMES), p, carrying=True)
    free = WalkingController(tuple(JOINT_NAMES), p)
    assert known.p.limits.max_forward == unmodelled.p.limits.max_forward == p.carrying.max_forward
    assert p.carrying.max_forward < free.p.limits.max_forward == p.limits.max_forward
    assert unmodelled.kin.mass == free.kin.mass < known.kin.mass


def test_the_blocked_swing_test_reads_the_force_less_what_the_planned_swing_acceleration_needs():
    """``swing.block_inertia`` = m: a swing F/T reading exactly m a (a the sole's planned acceleration, in the sole's
    yaw frame) reads as no push; with the option off the test reads the F/T's horizontal force as it is."""
    w, step, _, _ = _walker_in_single_support(swing={"block_inertia": 4.0})
    acc, pose = w.plan.sole_acceleration(step, w.time)
    assert np.hypot(*acc[:2]) > 1.0  # mid-swing: the sole accelerates
    inertial = np.array([*(rot(pose[3]).T @ (4.0 * acc[:2])), -20.0])
    assert w.swing.swing_push(step, inertial) == pytest.approx(0.0, abs=1e-9)
    shove = inertial + np.array([300.0, 0.0, 0.0])
    assert w.swing.swing_push(step, shove) == pytest.approx(300.0, rel=1e-9)
    off, step_off, _, _ = _walker_in_single_support()
    assert off.swing.swing_push(step_off, shove) == pytest.approx(np.hypot(*shove[:2]))


def test_walk_params_compose_frozen_groups_and_keep_the_former_names_that_other_code_reads():
    """``WalkParams`` is made of frozen configs; ``swing_block_land_time`` and ``carry_max_forward`` still read as
    before; the amputee's and the carrying gait are derived from the groups."""
    from dataclasses import FrozenInstanceError

    from aihgm.components.locomotion import WalkParams

    p = WalkParams.fast_gait()
    assert p.swing_block_land_time == p.swing.block_land_time == 0.3
    assert p.carry_max_forward == p.carrying.max_forward == 0.35 and WalkParams().carry_max_forward is None
    with pytest.raises(FrozenInstanceError):
        p.catch.threshold = 0.1
    amp = p.for_amputee()
    assert amp.timing == p.amputee.timing and amp.limits.max_forward == p.amputee.max_forward
    assert amp.catch.threshold == p.amputee.recover_threshold and amp.catch.share == 1.0
    assert p.for_carrying().limits.max_forward == 0.35 and WalkParams().for_carrying() == WalkParams()


def test_the_catch_policy_is_a_part_the_walker_can_be_given():
    """A walker class naming another :class:`CatchPolicy` (here the interface's own, which never re-aims) plans and
    steps with it: no catch is under way, and a landing keeps the planned lift."""
    from aihgm.components.locomotion import WalkingController
    from aihgm.components.locomotion.catch import CaptureStepCatch, CatchPolicy

    class NoCatch(WalkingController):
        catch_policy = CatchPolicy

    w = NoCatch(tuple(JOINT_NAMES))
    assert type(w.catch) is CatchPolicy and w.plan.catch is w.catch and w.commander.catch is w.catch
    assert not w.catch.catching and w.recoveries == 0
    assert isinstance(WalkingController(tuple(JOINT_NAMES)).catch, CaptureStepCatch)
