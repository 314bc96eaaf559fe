"""Each world compiles with each perturbation and does what it says, measured in simulation."""

import mujoco
import numpy as np
import pytest

from aihgm.body import geometry_extent_z
from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.components.impedance import default_gains, impedance_torque
from aihgm.sim.simulator import Simulator
from aihgm.worlds import WORLDS, build_world, parse_perturbation
from aihgm.worlds import box_door, conveyor, flat, penalty_kick
from aihgm.worlds.mechanisms import push_force
from aihgm.worlds.scene import add_free_box

PERTURBATIONS = ["obstacles", "push=100", "push=100,from=back,at=0.5", "incline=5", "glass=0.3", "glass", "amputate=right",
                 "amputate=left", "noise=0.01", "load=5"]


def stand(sim: Simulator, seconds: float) -> None:
    """Hold the nominal pose with the impedance reflex (the robot is just standing by)."""
    gains = default_gains(sim.joints)
    q_set = np.array([NOMINAL_POSE[n] for n in sim.joints])
    for _ in range(int(round(seconds / sim.dt))):
        belief = sim.sense()
        sim.step(impedance_torque(q_set, belief.q, belief.dq, gains.kp, gains.kd, sim.effort))


@pytest.mark.parametrize("world", list(WORLDS))
@pytest.mark.parametrize("perturbation", [None, *PERTURBATIONS])
def test_world_compiles_and_steps(world, perturbation):
    sim = Simulator(build_world(world, [perturbation] if perturbation else []))
    pelvis = sim.model.body("pelvis").id
    assert sim._robot_penetration() == 0.0  # the start pose overlaps nothing (floor, plates, ramps, furniture)
    assert geometry_extent_z(sim.model, sim.data, root=pelvis)[0] >= -1e-9
    for _ in range(50):
        sim.step(np.zeros(len(sim.joints)))
    assert np.all(np.isfinite(sim.data.qpos))
    worst = max([-c.dist for c in sim.data.contact[: sim.data.ncon]], default=0.0)
    assert worst < 0.01  # contacts stay shallow: nothing of the robot sinks through the ground


@pytest.mark.parametrize("text, message", [
    ("push", "needs a value"), ("push=-3", "must be positive"), ("push=100,from=above", "from='above'"),
    ("incline=abc", "is not a number"), ("incline=45", r"\(0, 20\]"), ("glass=0", r"\(0, 2\]"),
    ("amputate=middle", "choose right or left"), ("teleport", "unknown perturbation .teleport."), ("obstacles=3", "takes no value"),
    ("noise=-1", r"\[0, 0.1\] rad"), ("load=0", r"\(0, 20\] kg"), ("load", "needs a value"),
])
def test_bad_perturbations_are_named(text, message):
    with pytest.raises(ValueError, match=message):
        parse_perturbation(text)


def test_unknown_world_and_duplicate_perturbation():
    with pytest.raises(ValueError, match="unknown world 'moon'"):
        build_world("moon")
    with pytest.raises(ValueError, match="declared twice: glass"):
        build_world("flat", ["glass=0.3", "glass=0.5"])


def test_push_profile_impulse_and_peak():
    t = np.linspace(0, 0.1, 100001)
    force = np.array([push_force(x, 100.0) for x in t])
    assert np.trapezoid(force, t) == pytest.approx(200.0 / 3.0, rel=1e-6)
    assert force.max() == pytest.approx(1000.0, rel=1e-6)
    assert push_force(-0.01, 100.0) == 0.0 and push_force(0.11, 100.0) == 0.0


@pytest.mark.parametrize("side, sign", [("front", -1), ("back", 1)])
def test_push_is_applied_logged_and_moves_the_pelvis(side, sign):
    pushed, twin = Simulator(build_world("flat", [f"push=30,from={side},at=0.2"])), Simulator(build_world("flat"))
    for sim in (pushed, twin):
        stand(sim, 0.4)
    status = pushed.mechanism_status()
    assert status["push_applied_impulse_Ns"] == pytest.approx(20.0, rel=0.03)
    assert status["push_peak_force_N"] == pytest.approx(300.0, rel=0.01)
    assert sign * (pushed.pelvis_position()[0] - twin.pelvis_position()[0]) > 0.01  # against the same run unpushed
    assert np.all(pushed.data.xfrc_applied == 0.0)  # cleared after the push


def test_obstacles_are_three_free_5kg_boxes_resting_on_the_floor():
    sim = Simulator(build_world("box-door", ["obstacles"]))
    stand(sim, 0.5)
    for i, (x, y) in enumerate(box_door.LAYOUT.obstacles):
        body = sim.model.body(f"obstacle{i}")
        assert body.mass[0] == pytest.approx(5.0)
        np.testing.assert_allclose(sim.data.xpos[body.id], [x, y, 0.125], atol=2e-3)
    # Cardboard friction 0.5 against the floor: 0.3 g of push does not move a box, 0.7 g slides it at 0.2 g
    # (in the open floor of ``flat``; by the door a box would soon meet the wall).
    sim = Simulator(build_world("flat", ["obstacles"]))
    stand(sim, 0.5)
    slid = {}
    for i, share in ((0, 0.3), (1, 0.7)):
        body = sim.model.body(f"obstacle{i}").id
        start = sim.data.xpos[body][0]
        for _ in range(250):
            sim.data.xfrc_applied[body, 0] = share * 9.81 * 5.0  # a test probe, not the robot
            stand(sim, sim.dt)
        sim.data.xfrc_applied[body] = 0.0
        slid[share] = sim.data.xpos[body][0] - start
    assert abs(slid[0.3]) < 0.005
    assert slid[0.7] == pytest.approx(0.5 * 0.2 * 9.81 * 0.5**2, rel=0.15)


def test_incline_rises_and_falls_at_the_declared_slope():
    sim = Simulator(build_world("flat", ["incline=5"]))
    x0, y = flat.LAYOUT.incline_start
    heights = {}
    for x in np.linspace(x0 + 0.05, x0 + 1.45, 15):
        geom = np.array([-1], dtype=np.int32)
        distance = mujoco.mj_ray(sim.model, sim.data, np.array([x, y, 1.0]), np.array([0, 0, -1.0]), None, 1, -1, geom)
        heights[x] = 1.0 - distance
    xs, zs = np.array(list(heights)), np.array(list(heights.values()))
    crest = x0 + 0.75 * np.cos(np.deg2rad(5))
    up, down = xs < crest - 0.02, xs > crest + 0.02
    assert np.polyfit(xs[up], zs[up], 1)[0] == pytest.approx(np.tan(np.deg2rad(5)), rel=1e-3)
    assert np.polyfit(xs[down], zs[down], 1)[0] == pytest.approx(-np.tan(np.deg2rad(5)), rel=1e-3)
    assert zs.max() == pytest.approx(0.75 * np.sin(np.deg2rad(5)), abs=0.01)


def _slide_distance(world, mu_plate, where):
    """Push a 10 kg box with a 1.5-friction face horizontally at 0.6 g; return how far it slides in 0.5 s."""
    w = build_world(world, [f"glass={mu_plate}"] if mu_plate else [])
    add_free_box(w.spec, "probe", (0.2, 0.2, 0.1), (*where, 0.06), 10.0, friction=1.5)
    sim = Simulator(w)
    probe = sim.model.body("probe").id
    start = sim.data.xpos[probe].copy()
    for _ in range(250):
        sim.data.xfrc_applied[probe, 0] = 0.6 * 9.81 * 10.0  # test probe, not the robot
        stand(sim, sim.dt)
    return sim.data.xpos[probe][0] - start[0]


def test_glass_plate_is_slippery_although_the_probe_has_high_friction():
    on_glass = _slide_distance("flat", 0.3, (1.4, 0.0))
    on_floor = _slide_distance("flat", None, (1.4, 0.0))
    assert on_glass == pytest.approx(0.5 * (0.6 - 0.3) * 9.81 * 0.5**2, rel=0.1)  # slides at (0.6 − μ) g
    assert abs(on_floor) < 0.02  # μ = 1.5 holds it (settling creep only)


def test_a_carried_load_hangs_half_its_mass_at_each_hand_and_touches_nothing():
    sim = Simulator(build_world("flat", ["load=5"]))
    bare = Simulator(build_world("flat"))
    pelvis = sim.model.body("pelvis").id
    assert sim.model.body_subtreemass[pelvis] == pytest.approx(bare.model.body_subtreemass[pelvis] + 5.0)
    for side in ("left", "right"):
        load = sim.model.body(f"{side}_load")
        assert load.mass[0] == pytest.approx(2.5)
        np.testing.assert_allclose(sim.data.xpos[load.id], sim.data.site(f"{side}_hand").xpos, atol=1e-9)
        geom = sim.model.geom(f"{side}_load")
        assert geom.contype[0] == 0 and geom.conaffinity[0] == 0
    assert sim.joints == bare.joints


@pytest.mark.parametrize("side", ["right", "left"])
def test_amputation_removes_the_foot_and_the_stump_touches_the_ground(side):
    sim = Simulator(build_world("flat", [f"amputate={side}"]))
    names = {sim.model.body(i).name for i in range(sim.model.nbody)}
    assert f"{side}Foot" not in names and f"{side}COP_Frame" not in names
    assert f"{side}AnkleRoll" not in sim.joints and len(sim.joints) == 22
    assert sim.sides == (("left",) if side == "right" else ("right",))
    with pytest.raises(KeyError, match=f"no sensor '{side}_foot_ft:force'"):
        sim.sensor(f"{side}_foot_ft:force")
    shank, floor = sim.model.geom(f"{side}_shank").id, sim.model.geom("floor").id
    touched = False
    for _ in range(300):
        sim.step(np.zeros(len(sim.joints)))
        touched |= any({c.geom1, c.geom2} == {shank, floor} for c in sim.data.contact[: sim.data.ncon])
    assert touched


def test_box_door_layout_and_button_opens_the_door():
    sim = Simulator(build_world("box-door"))
    np.testing.assert_allclose(sim.pelvis_position()[:2], (0.2, 0.0))
    box = sim.model.body("box").id
    stand(sim, 0.5)
    assert sim.data.xpos[box][2] == pytest.approx(1.0, abs=0.005)  # resting on table 1
    assert abs(sim.data.joint("door_hinge").qpos[0]) < 1e-3  # shut while the button is untouched
    button = sim.model.geom("door_button").id
    for _ in range(1750):  # a test probe presses the button with 20 N (not the robot)
        sim.data.xfrc_applied[sim.model.geom_bodyid[button], 0] = 20.0
        stand(sim, sim.dt)
    status = sim.mechanism_status()
    assert status["door_button_pressed_at_s"] is not None and status["door_angle_deg"] == pytest.approx(120.0)
    assert np.rad2deg(-sim.data.joint("door_hinge").qpos[0]) == pytest.approx(120.0, abs=3.0)


def test_conveyor_belts_carry_the_box_and_the_button_starts_belt_two():
    w = build_world("conveyor")
    add_free_box(w.spec, "parcel", (0.25, 0.25, 0.15), (conveyor.BELT_X, -0.8, conveyor.BELT_TOP + 0.08), 2.0, friction=2.0)
    sim = Simulator(w)
    box, parcel = sim.model.body("box").id, sim.model.body("parcel").id
    stand(sim, 0.5)
    y_box, y_parcel = sim.data.xpos[box][1], sim.data.xpos[parcel][1]
    stand(sim, 2.0)
    speed = (y_box - sim.data.xpos[box][1]) / 2.0
    assert speed == pytest.approx(conveyor.BELT_SPEED, rel=0.15)  # rides belt 1 towards the robot's side
    assert abs(sim.data.xpos[parcel][1] - y_parcel) < 0.01  # belt 2 is stopped
    button = sim.model.body("belt2_button").id
    for _ in range(100):
        sim.data.xfrc_applied[button, 2] = -20.0  # a test probe presses the button
        stand(sim, 0.002)
    sim.data.xfrc_applied[button, 2] = 0.0
    stand(sim, 0.5)  # the belt ramps up to speed
    y_parcel = sim.data.xpos[parcel][1]
    stand(sim, 1.0)
    assert sim.mechanism_status()["belt2_running"]
    assert (y_parcel - sim.data.xpos[parcel][1]) / 1.0 == pytest.approx(conveyor.BELT_SPEED, rel=0.15)
    assert sim.data.xpos[parcel][2] == pytest.approx(conveyor.BELT_TOP + 0.075, abs=0.01)  # riding, not bouncing
    stand(sim, 8.0)
    assert sim.data.xpos[box][1] == pytest.approx(conveyor.BELTS["belt1"][1] + 0.15 + 0.03, abs=0.05)  # held by the end stop


def test_penalty_kick_dimensions_and_goal_detection():
    sim = Simulator(build_world("penalty-kick"))
    ball = sim.model.body("ball")
    assert ball.mass[0] == pytest.approx(0.43) and sim.model.geom("ball").size[0] == pytest.approx(0.11)
    assert penalty_kick.GOAL_LINE_X - penalty_kick.SPOT[0] == pytest.approx(11.0)
    left, right = sim.data.geom_xpos[sim.model.geom("post_left").id], sim.data.geom_xpos[sim.model.geom("post_right").id]
    assert (left[1] - right[1]) - 2 * penalty_kick.POST_RADIUS == pytest.approx(7.32)
    bar = sim.data.geom_xpos[sim.model.geom("crossbar").id]
    assert bar[2] - penalty_kick.POST_RADIUS == pytest.approx(2.44)
    sim.data.joint("ball_free").qvel[:3] = (12.0, 0.5, 2.0)  # a test kick of the ball, not of the robot
    scored = False
    for _ in range(1000):
        stand(sim, 0.002)
        scored |= penalty_kick.ball_in_goal(sim.data.xpos[ball.id])
    assert scored


def test_encoder_noise_is_a_world_parameter():
    sim = Simulator(build_world("flat", ["noise=0.01"]), seed=5)
    assert sim.world.encoder_noise == 0.01 and Simulator(build_world("flat")).encoder_noise == 1e-3
    errors = np.array([sim.sense().q - sim.joint_positions() for _ in range(200)])
    assert errors.std() == pytest.approx(0.01, rel=0.05)
    quiet = Simulator(build_world("flat", ["noise=0"]))
    assert np.array_equal(quiet.sense().q, quiet.joint_positions())


def test_conveyor_button_rests_unpressed_and_needs_a_deliberate_push():
    sim = Simulator(build_world("conveyor"))
    stand(sim, 1.0)
    assert sim.data.joint("belt2_button_slide").qpos[0] < 0.001 and not sim.mechanism_status()["belt2_running"]
    button = sim.model.body("belt2_button").id
    for _ in range(250):
        sim.data.xfrc_applied[button, 2] = -2.0  # a resting hand's weight (test probe): below the 3 N preload
        stand(sim, sim.dt)
    assert not sim.mechanism_status()["belt2_running"]
