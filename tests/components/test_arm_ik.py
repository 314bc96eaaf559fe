"""Hand IK (Pinocchio), checked against MuJoCo's own kinematics of the same robot (an independent computation)."""

import mujoco
import numpy as np
import pytest

from aihgm.body.valkyrie_mjcf import MODEL_PATH
from aihgm.components.arm_ik import HandIK


@pytest.fixture(scope="module")
def ik():
    return HandIK()


@pytest.fixture(scope="module")
def mujoco_hands():
    """Palm positions in the pelvis frame by MuJoCo, for arm joints ``q`` (``HandIK.joints`` order), torso at 0."""
    model = mujoco.MjModel.from_xml_path(str(MODEL_PATH))
    data = mujoco.MjData(model)

    def hands(joints, q):
        data.qpos[:] = 0.0
        data.qpos[3] = 1.0  # pelvis at the origin, upright
        for name, value in zip(joints, q):
            data.joint(name).qpos[0] = value
        mujoco.mj_kinematics(model, data)
        return {side: data.site(f"{side}_hand").xpos.copy() for side in ("right", "left")}

    hands.model = model
    return hands


def _right_shoulder(model):
    """The right shoulder's centre in the pelvis frame, by MuJoCo in the zero pose."""
    data = mujoco.MjData(model)
    data.qpos[:] = 0.0
    data.qpos[3] = 1.0
    mujoco.mj_kinematics(model, data)
    return data.xpos[model.body("rightShoulderRollLink").id].copy()


def test_solutions_put_mujocos_hands_on_the_targets(ik, mujoco_hands):
    rng = np.random.default_rng(1)
    solved = 0
    for _ in range(30):
        q = ik.nominal + 0.5 * (rng.uniform(ik.lower, ik.upper) - ik.nominal)  # a posture near the nominal one
        targets = mujoco_hands(ik.joints, q)
        result = ik.solve(targets)
        if result.reachable:
            solved += 1
            reached = mujoco_hands(ik.joints, result.q)
            for side in targets:
                assert np.linalg.norm(reached[side] - targets[side]) < 1e-3
    assert solved >= 27


def test_a_target_beyond_the_elbow_limit_ends_on_the_limit(ik, mujoco_hands):
    # A point 0.2 m from the right shoulder needs the elbow folded past its 2.174 rad limit.
    target = _right_shoulder(mujoco_hands.model) + np.array([0.2, 0.0, 0.0])
    result = ik.solve({"right": target})
    elbow = ik.joints.index("rightElbowPitch")
    assert not result.reachable
    assert result.q[elbow] == pytest.approx(ik.upper[elbow], abs=1e-6)
    reached = mujoco_hands(ik.joints, result.q)["right"]
    assert result.error_m["right"] == pytest.approx(np.linalg.norm(reached - target), abs=1e-6)


def test_a_far_target_is_flagged_and_the_arm_points_at_it(ik, mujoco_hands):
    shoulder = _right_shoulder(mujoco_hands.model)
    far = np.array([1.5, -0.3, 0.3])
    result = ik.solve({"right": far})
    hand = mujoco_hands(ik.joints, result.q)["right"]
    assert not result.reachable and result.error_m["right"] > 0.5
    cosine = (hand - shoulder) @ (far - shoulder) / np.linalg.norm(hand - shoulder) / np.linalg.norm(far - shoulder)
    assert cosine > 0.95


def test_the_posture_pull_does_not_disturb_the_hand_task(ik):
    targets = {"right": np.array([0.45, -0.25, 0.05]), "left": np.array([0.4, 0.3, -0.05])}
    loose, pulled = HandIK(posture_gain=0.0).solve(targets), HandIK(posture_gain=0.5).solve(targets)
    assert loose.reachable and pulled.reachable
    assert np.linalg.norm(pulled.q - ik.nominal) < np.linalg.norm(loose.q - ik.nominal)  # closer to the nominal posture


def test_bad_input_is_named(ik):
    with pytest.raises(ValueError, match="right hand target must be 3 finite numbers"):
        ik.solve({"right": (0.1, 0.2)})
    with pytest.raises(KeyError, match="unknown hand"):
        ik.solve({"middle": (0.1, 0.2, 0.3)})
    with pytest.raises(ValueError, match="at least one hand target"):
        ik.solve({})
    with pytest.raises(KeyError, match="unknown torso joint"):
        ik.hand_positions(ik.nominal, {"neckYaw": 0.1})
    with pytest.raises(ValueError, match="max_iterations >= 1"):
        HandIK(max_iterations=0)


def test_torso_yaw_extends_the_reach_for_the_conveyor():
    arms_only, with_torso = HandIK(), HandIK(use_torso_yaw=True)
    targets = {"right": (0.2, -0.7, 0.3), "left": (0.6, -0.1, 0.1)}  # both hands turned to the right
    a, b = arms_only.solve(targets), with_torso.solve(targets)
    assert b.joints[0] == "torsoYaw" and b.q[0] < -0.2
    assert max(b.error_m.values()) < 0.25 * max(a.error_m.values())


def test_the_workspace_check_finds_every_posture_in_the_joint_box_and_measures_what_lies_outside(ik, mujoco_hands):
    """Hands put anywhere in the joint box by MuJoCo (also far from the nominal posture, where one IK start fails)
    are inside the workspace; a point beyond the arm's length is outside by at least the excess."""
    rng = np.random.default_rng(2)
    for _ in range(10):
        targets = mujoco_hands(ik.joints, rng.uniform(ik.lower, ik.upper))
        assert max(ik.residuals(targets).values()) < 5e-3
    shoulder = _right_shoulder(mujoco_hands.model)
    hand_at_rest = mujoco_hands(ik.joints, np.zeros(len(ik.joints)))["right"]
    far = shoulder + np.array([1.0, 0.0, 0.0])
    residual = ik.residuals({"right": far})["right"]
    assert residual >= 1.0 - 1.05 * np.linalg.norm(hand_at_rest - shoulder)
    assert residual == pytest.approx(min(ik.solve({"right": far}).error_m["right"], residual), abs=1e-9)
