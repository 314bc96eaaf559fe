"""The planning level of task 1: its written-down model, and the expected-free-energy planner's choices."""

import numpy as np
import pytest

from aihgm.messages._level_common import LevelOptions
from aihgm.messages.level_categorical import CategoricalLevel
from aihgm.model import HierarchicalModel
from aihgm.robot import box_door_plan as plan
from aihgm.robot.planning import TaskPlanning


def _level(policy_len=3):
    model = HierarchicalModel([plan.box_door_planning_level(period=1)], [])
    return model, CategoricalLevel(model, 0, LevelOptions(policy_len=policy_len, planner="efe"))


def test_the_transitions_and_likelihoods_are_distributions():
    lv = plan.box_door_planning_level()
    for name, cond in lv.transitions.items():
        np.testing.assert_allclose(np.asarray(cond.probs).sum(axis=0), 1.0, err_msg=name)
    for name, cond in lv.likelihoods.items():
        np.testing.assert_allclose(np.asarray(cond.probs).sum(axis=0), 1.0, err_msg=name)


def test_one_action_controls_four_factors_with_one_value_per_policy_step():
    _, level = _level(policy_len=2)
    assert level.policies.shape == (len(plan.SUBGOALS) ** 2, 2, 4)
    assert np.all(np.asarray(level.policies) == np.asarray(level.policies)[..., :1])


@pytest.mark.parametrize("state, chosen", [
    (("elsewhere", "on_table1", "closed", "nominal"), "table1+"),
    (("table1", "on_table1", "closed", "nominal"), "table1+box"),
    (("table1", "in_hands", "closed", "box"), "table2+"),
    (("table2", "in_hands", "closed", "box"), "table2+nominal"),
    (("table2", "on_table2", "closed", "nominal"), "door+"),
    (("door", "on_table2", "closed", "nominal"), "door+button"),
    (("door", "on_table2", "open", "button"), "goal+"),
])
def test_expected_free_energy_picks_the_next_sub_task_from_a_hand_made_belief(state, chosen):
    model, level = _level()
    planning = TaskPlanning(model, dict, "efe")
    labels = (plan.PLACES, plan.BOX, plan.DOOR, plan.ARM_MODES)
    belief = {f: np.eye(len(lab))[lab.index(s)] for f, lab, s in zip(level.order, labels, state)}
    q_goal = planning.choose(belief, {})
    assert np.isclose(q_goal.sum(), 1.0)
    assert plan.SUBGOALS[int(np.argmax(q_goal))].startswith(chosen)


def test_the_random_planner_is_the_uniform_habit_and_reproducible():
    model, _ = _level()
    seen = {"near": 0, "box_on_table": 1, "box_in_hands": 0, "door_open": 0, "arms_nominal": 1}
    goals = []
    for _ in range(2):
        planning = TaskPlanning(model, lambda: seen, "random", seed=3)
        goals.append([planning.update()["goal"] for _ in range(12)])
    assert goals[0] == goals[1] and len(set(goals[0])) > 3


def test_unknown_planner_and_sub_goal_are_named():
    model, _ = _level()
    with pytest.raises(ValueError, match="unknown planner 'greedy'"):
        TaskPlanning(model, dict, "greedy")
    with pytest.raises(ValueError, match="sub-goal 12"):
        plan.decode(12)
