"""Task 1 on the robot: the planning level's first sub-goals carried out by the stability level (grasp by squeezing)."""

import numpy as np

from aihgm.robot.runner import Runner
from aihgm.tasks.box_door import BoxDoor
from aihgm.worlds.box_door import BOX_SIZE, TABLE_HEIGHT


def test_the_efe_planner_walks_to_table_1_and_the_hands_lift_the_box_by_squeezing_it():
    task = BoxDoor("efe")
    runner = Runner(task, seed=0, duration=12.5, out_dir=False)
    summary = runner.run()
    assert not summary["fell"]
    goals = [row["goal"] for row in summary["subgoal_timeline"]]
    held = goals.index("table2+nominal")  # (the first sub-goal chosen once the box is seen in the hands)
    assert all(g.startswith("table1+") for g in goals[:held]) and "table1+box" in goals[:held]
    stages = [stage for _, program, stage in summary["arm_motions"] if program == "grasp"]
    assert stages == ["raise", "open", "squeeze", "lift"]
    box = runner.sim.data.body("box").xpos  # (ground truth: off the table, held between the palms, no weld)
    assert box[2] > TABLE_HEIGHT + BOX_SIZE[2] / 2 + 0.05
    assert runner.sim.model.neq == 0 or not np.any(runner.sim.data.eq_active)
    assert summary["subgoal_timeline"][-1]["observed"]["box_in_hands"] == 1
