"""The generated Valkyrie model: numbers from the table, no drift from the committed XML, Pinocchio agreement."""

import json
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from aihgm.body import JOINT_NAMES, describe, valkyrie_table as table
from aihgm.body.pinocchio_model import frame_positions, load_pinocchio, pinocchio_configuration
from aihgm.body.valkyrie_mjcf import MODEL_PATH, valkyrie_xml


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(MODEL_PATH))


def test_committed_xml_matches_the_generator():
    assert MODEL_PATH.read_text() == valkyrie_xml(), "models/valkyrie/valkyrie.xml drifted: run python -m aihgm.body.valkyrie_mjcf"


def test_mass_height_and_timestep(model):
    info = describe("valkyrie")
    assert 125.0 <= info["total_mass_kg"] <= 140.0
    assert info["total_mass_kg"] == pytest.approx(sum(link.mass for link in table.LINKS.values()), abs=1e-6)
    assert 1.80 <= info["height_m"] <= 1.92  # the paper: 1.87 m
    assert model.opt.timestep == pytest.approx(0.002)


def test_free_base_and_23_hinges_with_table_limits(model):
    assert model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE and model.body_parentid[model.jnt_bodyid[0]] == 0
    hinges = [model.joint(i) for i in range(model.njnt) if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE]
    assert [j.name for j in hinges] == list(JOINT_NAMES) and len(hinges) == 23
    for spec in table.JOINTS:
        joint, actuator = model.joint(spec.name), model.actuator(spec.name)
        np.testing.assert_allclose(joint.range, [spec.lower, spec.upper])
        np.testing.assert_allclose(model.jnt_axis[joint.id], spec.axis)
        assert model.jnt_limited[joint.id]
        np.testing.assert_allclose(actuator.ctrlrange, [-spec.effort, spec.effort])
        assert model.actuator_ctrllimited[actuator.id] and model.actuator_trnid[actuator.id, 0] == joint.id
        assert model.dof_damping[joint.dofadr[0]] == pytest.approx(table.JOINT_DAMPING)


def test_velocity_limits_and_efforts_reported(model):
    info = describe("valkyrie")
    by_name = {j["name"]: j for j in info["joints"]}
    assert by_name["rightKneePitch"] == {"name": "rightKneePitch", "lower": -0.083, "upper": 2.057, "effort": 350.0, "velocity": 6.11}
    assert by_name["leftElbowPitch"]["effort"] == 65.0 and by_name["torsoYaw"]["velocity"] == 5.89


def test_sensors_and_friction(model):
    names = {model.sensor(i).name for i in range(model.nsensor)}
    for side in ("left", "right"):
        assert {f"{side}_foot_ft:force", f"{side}_foot_ft:torque", f"{side}_hand:position"} <= names
    for imu in ("pelvis_imu", "torso_imu"):
        assert {f"{imu}:orientation", f"{imu}:gyro", f"{imu}:accelerometer"} <= names
    assert {f"q:{j}" for j in JOINT_NAMES} | {f"dq:{j}" for j in JOINT_NAMES} <= names
    assert model.geom("right_sole").friction[0] == pytest.approx(table.FOOT_FRICTION)
    assert model.geom("left_forearm").friction[0] == pytest.approx(table.HAND_FRICTION)


def test_pinocchio_and_mujoco_agree_on_hands_and_feet(model):
    pin_model, pin_data = load_pinocchio()
    assert pin_model.nq == model.nq and pin_model.nv == model.nv
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    frames = ["right_hand", "left_hand", "right_sole_centre", "left_sole_centre"]
    worst = 0.0
    for _ in range(100):
        quat = rng.normal(size=4)
        data.qpos[:3] = rng.uniform(-2, 2, 3)
        data.qpos[3:7] = quat / np.linalg.norm(quat)
        data.qpos[7:] = rng.uniform(model.jnt_range[1:, 0], model.jnt_range[1:, 1])
        mujoco.mj_kinematics(model, data)
        positions = frame_positions(pin_model, pin_data, pinocchio_configuration(data.qpos), frames)
        for name in frames:
            worst = max(worst, np.abs(positions[name] - data.site(name).xpos).max())
    assert worst < 1e-6


def test_model_show_json_is_one_object():
    out = subprocess.run([sys.executable, "-m", "aihgm.cli", "model", "show", "valkyrie", "--json"], capture_output=True,
                         text=True, check=True)
    info = json.loads(out.stdout)
    assert {"name", "total_mass_kg", "height_m", "joints", "sensors"} <= set(info)
    assert {"name", "lower", "upper", "effort", "velocity"} == set(info["joints"][0])


def test_unknown_robot_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown robot 'atlas'"):
        describe("atlas")


def test_velocity_limits_live_in_the_model_and_bind_the_drives():
    from aihgm.sim.simulator import Simulator
    from aihgm.worlds import build_world

    sim = Simulator(build_world("flat"), actuator_time_constant=0.0)  # (the drives' lag apart: tests/sim)
    np.testing.assert_allclose(sim.velocity_limit, [j.velocity for j in table.JOINTS])
    elbow = sim.joints.index("rightElbowPitch")
    sim.data.qvel[sim._qvel[elbow]] = 12.0  # beyond its 11.5 rad/s
    torque = np.zeros(len(sim.joints))
    torque[elbow] = 50.0
    sim.step(torque)
    assert sim.data.ctrl[sim._actuator[elbow]] == 0.0  # cannot speed it up further
    sim.data.qvel[sim._qvel[elbow]] = 12.0
    torque[elbow] = -50.0
    sim.step(torque)
    assert sim.data.ctrl[sim._actuator[elbow]] == -50.0  # braking is allowed


@pytest.mark.filterwarnings("ignore:invalid value encountered in dot:RuntimeWarning")
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_torque_that_is_not_finite_or_of_the_wrong_shape_is_refused(bad):
    from aihgm.sim.simulator import Simulator
    from aihgm.worlds import build_world

    sim = Simulator(build_world("flat"))
    torque = np.zeros(len(sim.joints))
    torque[4] = bad
    with pytest.raises(ValueError, match="NaN or inf"):
        sim.step(torque)
    with pytest.raises(ValueError, match="torque must have shape"):
        sim.step(np.zeros(len(sim.joints) + 1))
    sim.step(np.full(len(sim.joints), 1e308))  # finite, however large: clipped at the effort limits
    np.testing.assert_array_equal(sim.data.ctrl[sim._actuator], sim.effort)


def test_the_joint_noise_drawn_in_blocks_is_the_stream_of_one_draw_per_channel_per_step():
    """``sense_joints`` draws its noise ``NOISE_BLOCK`` steps at a time: the same numbers, in the same order, as an
    encoder draw and a velocity draw at every step (so a seed's runs do not depend on the block size)."""
    from aihgm.sim.simulator import NOISE_BLOCK, Simulator
    from aihgm.worlds import build_world

    sim = Simulator(build_world("flat"), seed=3, encoder_noise=0.001)
    assert sim.velocity_noise > 0
    rng, n = np.random.default_rng(3), len(sim.joints)
    for _ in range(NOISE_BLOCK + 5):  # across a block's end
        q, dq = sim.sense_joints()
        np.testing.assert_array_equal(q, sim.data.qpos[sim._qpos] + rng.normal(0.0, 0.001, n))
        np.testing.assert_array_equal(dq, sim.data.qvel[sim._qvel] + rng.normal(0.0, sim.velocity_noise, n))


@pytest.mark.parametrize("angle", [0.0, 0.3, 1.2, np.pi])
def test_the_pelvis_tilt_and_height_read_from_the_simulator_state(angle):
    """``pelvis_tilt`` is the angle between the pelvis z axis and the vertical, for a base rolled by ``angle``
    (upside down included); ``pelvis_height`` is the pelvis origin's z (both read every step by the fall check)."""
    from aihgm.sim.simulator import Simulator
    from aihgm.worlds import build_world

    sim = Simulator(build_world("flat"))
    base = sim.data.qpos[sim._base_qpos:sim._base_qpos + 7]
    base[2] = 0.7
    base[3:] = (np.cos(angle / 2), np.sin(angle / 2), 0.0, 0.0)
    mujoco.mj_kinematics(sim.model, sim.data)
    assert sim.pelvis_tilt() == pytest.approx(angle, abs=1e-7)
    assert sim.pelvis_height() == sim.pelvis_position()[2] == 0.7
