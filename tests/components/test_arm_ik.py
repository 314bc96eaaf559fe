"""Hand IK: forward-kinematics round trip, joint limits always respected, unreachable targets flagged."""

import numpy as np
import pytest

from aihgm.components.arm_ik import HandIK


@pytest.fixture(scope="module")
def ik():
    return HandIK()


def test_round_trip_through_forward_kinematics(ik):
    rng = np.random.default_rng(1)
    solved = 0
    for _ in range(30):
        q = rng.uniform(ik.lower, ik.upper)
        q = ik.nominal + 0.5 * (q - ik.nominal)  # targets reachable from a nearby posture
        targets = ik.hand_positions(q)
        result = ik.solve(targets)
        reached = ik.hand_positions(result.q)
        if result.reachable:
            solved += 1
            for side in targets:
                assert np.linalg.norm(reached[side] - targets[side]) < 1e-3
    assert solved >= 27  # local DLS from the nominal posture solves nearly all of these


@pytest.mark.parametrize("targets", [{"right": (2.0, -0.3, 0.0)}, {"right": (0.3, -0.3, 0.3), "left": (0.0, 0.0, -1.0)},
                                     {"left": (0.2, -0.6, 0.2)}])
def test_unreachable_targets_are_flagged_and_limits_hold(ik, targets):
    result = ik.solve(targets)
    assert not result.reachable
    assert np.all(result.q >= ik.lower - 1e-12) and np.all(result.q <= ik.upper + 1e-12)
    assert np.all(np.isfinite(result.q))


def test_nearest_reachable_for_a_far_target_points_at_it(ik):
    far = np.array([1.5, -0.3, 0.3])
    result = ik.solve({"right": far})
    hand = ik.hand_positions(result.q)["right"]
    shoulder = ik.hand_positions(ik.nominal)["right"] * 0 + np.array([0.0, -0.25, 0.32])
    direction = (hand - shoulder) / np.linalg.norm(hand - shoulder)
    assert direction @ ((far - shoulder) / np.linalg.norm(far - shoulder)) > 0.95
    assert result.error_m["right"] == pytest.approx(np.linalg.norm(far - hand))


def test_limits_hold_on_random_targets(ik):
    rng = np.random.default_rng(2)
    for _ in range(20):
        result = ik.solve({"right": rng.uniform(-1, 1, 3), "left": rng.uniform(-1, 1, 3)})
        assert np.all(result.q >= ik.lower) and np.all(result.q <= ik.upper)


def test_bad_input_is_named(ik):
    with pytest.raises(ValueError, match="right hand target must be 3 finite numbers"):
        ik.solve({"right": (0.1, 0.2)})
    with pytest.raises(KeyError, match="unknown hand"):
        ik.solve({"middle": (0.1, 0.2, 0.3)})
    with pytest.raises(KeyError, match="unknown torso joint"):
        ik.hand_positions(ik.nominal, {"neckYaw": 0.1})


def test_torso_yaw_extends_the_reach_for_the_conveyor():
    arms_only, with_torso = HandIK(), HandIK(use_torso_yaw=True)
    targets = {"right": (0.2, -0.7, 0.3), "left": (0.6, -0.1, 0.1)}  # both hands turned to the right
    a, b = arms_only.solve(targets), with_torso.solve(targets)
    assert b.joints[0] == "torsoYaw" and b.q[0] < -0.2 and with_torso.lower[0] <= b.q[0] <= with_torso.upper[0]
    assert max(b.error_m.values()) < 0.25 * max(a.error_m.values())
