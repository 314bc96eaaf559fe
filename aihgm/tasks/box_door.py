"""``aihgm run box-door --planner efe|dqn|random``: task 1, the box to table 2, the button, through the door.

A configuration of the one runner (:mod:`aihgm.robot.runner`) with the task's own planning level
(:func:`aihgm.robot.box_door_plan.box_door_planning_level`, inverted every 2 s by
:class:`aihgm.robot.planning.TaskPlanning`). Its action, a pelvis goal with an arm mode, goes down to the stability
level, whose components carry it out:

- ``legs``: the walker, on a route around the tables and the wall (:func:`aihgm.components.locomotion.route.plan_route`)
  to the goal's stance; the goal beyond the door is the door's stance while the door is seen shut;
- ``arms``: :class:`aihgm.components.manipulation.Manipulation` (grasp by squeezing, carry, place, press) through the
  minimum-jerk MPC and hand IK.

The planning level's observations are the stability level's beliefs carried up (:meth:`BoxDoor.observe`): where the
pelvis is (leg odometry) among the stances; the box in the hands by a model-based grip test (the palms, by forward
kinematics of the joint-state belief, held apart by the box's width, with the box seen between them); the box on a
table, the door open, both seen by the head camera (:meth:`~aihgm.sim.simulator.Simulator.see`, declared noise);
the arms nominal from the joint-state belief. No simulator flag is read by a controller; ground truth is read only
for the summary.

Success: the box on table 2 and the pelvis within ``SUCCESS_RADIUS`` of the final goal, without a fall. Each seed
varies the start pose, the sensor noise and the box's place on table 1 (±3 cm).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.components.arm_ik import TORSO_JOINTS
from aihgm.components.locomotion import WalkingController, WalkParams
from aihgm.components.locomotion.route import plan_route
from aihgm.components.manipulation import PALM_RADIUS, Manipulation
from aihgm.components.reaching import ArmReacher
from aihgm.robot import box_door_plan as plan
from aihgm.robot.planning import PLANNERS, TaskPlanning
from aihgm.robot.runner import Command, Task
from aihgm.tasks.stand import STANDING_STEP_MARGIN
from aihgm.tasks.walk import start_pose
from aihgm.worlds.box_door import BOX_SIZE, TABLE_HEIGHT, TABLES, WALL_X

SUCCESS_RADIUS = 0.25  # m, the pelvis from the final goal
# ``--spawn``: where the robot starts, as in the seed's training spawns: the world's start, or standing at table 1
# (the box in front), or at the door's button with the box already on table 2
SPAWNS = ("start", "table1", "door")
BOX_ON_TABLE2 = (2.9, -0.5)
STANCES = {"table1": (0.36, 0.0), "table2": (2.43, -0.5), "door": (4.43, -2.70), "goal": (6.4, -2.0)}  # heading +x
NEAR_M = 0.3  # m: the pelvis this close to a stance is there
AT_STANCE_M, REAIMS = 0.12, 2  # m: the arms act with the pelvis this close to the stance, after at most REAIMS re-aims
WAYPOINT_M = 0.2  # m: an intermediate waypoint this close is passed
BACK_OFF_M = 0.35  # m, straight back from a table's stance (every stance faces +x) before the route turns away
# m, around the map's footprints: the legs and hips under a table's top; the arms' span at the tables' legs; the
# arms' swing and the sway of the walk at the wall and the door
CLEARANCE = {"top": 0.3, "leg": 0.42, "wall": 0.6}
BOX_JITTER = 0.03  # m, the box's place on table 1 per seed
SETTLE_TIME = 1.0  # s, success held this long ends the run
GRIP_BAND = (0.14, 0.05)  # m, the palms' gap below and above the box's width plus the palms' that counts as a grip
BUTTON_HALF_DEPTH = 0.02  # m, from the button's centre to its face (the wall's normal is −x)


class BoxDoor(Task):
    name, command, world = "box-door", "walk", "box-door"

    def __init__(self, planner: str = "efe", spawn: str = "start"):
        if planner not in PLANNERS:
            raise ValueError(f"box-door: --planner must be one of {', '.join(PLANNERS)}, got {planner!r}")
        if spawn not in SPAWNS:
            raise ValueError(f"box-door: --spawn must be one of {', '.join(SPAWNS)}, got {spawn!r}")
        if planner == "dqn":
            from aihgm.planners.dqn import DEFAULT_WEIGHTS

            if not DEFAULT_WEIGHTS.exists():
                raise ValueError(f"box-door --planner dqn: no trained weights at {DEFAULT_WEIGHTS}; train them with "
                                 "`aihgm train planner --task box-door --install`")
        self.planner, self.spawn = planner, spawn
        self.default_duration = 60.0 if planner == "random" else 120.0
        self.trace: list[tuple] = []
        self.done_at: float | None = None
        self.events: dict[str, float] = {}

    def start_pose(self, seed):
        self.seed = seed
        return start_pose(seed)

    def start_place(self, world):
        return None if self.spawn == "start" else (*STANCES[self.spawn], 0.0)

    def planning_level(self):
        return plan.box_door_planning_level()

    def planning(self, model, seed):
        dqn = None
        if self.planner == "dqn":
            from aihgm.planners.dqn import DQNPolicy

            dqn = DQNPolicy()
        self.plan = TaskPlanning(model, self.observe, self.planner, seed, dqn=dqn)
        return self.plan

    # -- set-up -----------------------------------------------------------------------------------------------------
    def setup(self, sim, kinematics, estimator):
        self.sim = sim
        rng = np.random.default_rng([self.seed, 5_003])
        # (the seed's spawn at the door: the box already delivered)
        box0 = np.array([*BOX_ON_TABLE2, TABLE_HEIGHT + BOX_SIZE[2] / 2]) if self.spawn == "door" else sim.data.body("box").xpos.copy()
        sim.place_object("box_free", box0 + [*rng.uniform(-BOX_JITTER, BOX_JITTER, 2), 0.0])
        params = WalkParams.fast_gait()  # (it steps, standing, when the DCM leaves the feet: as ``aihgm run stand``)
        params = replace(params, catch=replace(params.catch, standing_margin=STANDING_STEP_MARGIN))
        self.walker = WalkingController(sim.joints, params, start=sim.world.start, carrying=True, estimator=estimator)
        self.walker.set_target(*sim.world.start[:2], 0.0)
        reacher = ArmReacher(dt=self.walker.p.period)
        self.arm_index = np.array([sim.joints.index(n) for n in reacher.joints])
        self.torso_index = {n: sim.joints.index(n) for n in TORSO_JOINTS}
        self.nominal_arms = np.array([NOMINAL_POSE[n] for n in reacher.joints])
        self.hands = Manipulation(reacher, self.nominal_arms, BOX_SIZE[1] / 2)
        self.route: list[np.ndarray] = []
        self.route_goal, self._offset_aimed, self._held_still, self._reaims = None, False, False, 0
        self.st, self.q = None, None

    # -- the ascending messages -------------------------------------------------------------------------------------
    def _to_pelvis(self, p):
        st = self.st
        return st.R.T @ (np.asarray(p, float) - st.pelvis)

    def _to_world(self, p):
        """A point seen in the pelvis frame, placed in the world by the believed pelvis pose."""
        st = self.st
        return st.pelvis + st.R @ np.asarray(p, float)

    def observe(self) -> dict[str, int]:
        """The planning level's observations (outcome indices of :data:`~aihgm.robot.box_door_plan.MODALITIES`)."""
        st = self.st
        pelvis = np.asarray(st.pelvis[:2], float)
        near = 0
        for k, place in enumerate(plan.PLACES[1:], start=1):
            if np.hypot(*(pelvis - STANCES[place])) < (SUCCESS_RADIUS if place == "goal" else NEAR_M):
                near = k
        box = self._to_world(self.seen["box"])
        in_hands = self.gripping
        on_table = 0
        if not in_hands:
            for k, name in enumerate(("table1", "table2"), start=1):
                if self._over(name, box) and -0.05 < box[2] - TABLE_HEIGHT - BOX_SIZE[2] / 2 < 0.1:
                    on_table = k
        door_open = int(self._door_open())
        nominal = int(np.max(np.abs(self.q[self.arm_index] - self.nominal_arms)) < 0.2)
        return {"box_in_hands": int(in_hands), "box_on_table": on_table, "door_open": door_open,
                "arms_nominal": nominal, "near": near}

    def _grip(self) -> bool:
        """The model-based grip test: both palms (forward kinematics of the joint-state belief) held apart by about
        the box's width plus the palms' while squeezing it, with the box seen between them."""
        hands = self.hands.reacher.ik.hand_positions(self.q[self.arm_index], self._torso())
        gap = float(np.linalg.norm(hands["left"] - hands["right"]))
        between = float(np.linalg.norm((hands["left"] + hands["right"]) / 2 - self.seen["box"]))
        width = BOX_SIZE[1] + 2 * PALM_RADIUS
        return self.hands.holding and width - GRIP_BAND[0] < gap < width + GRIP_BAND[1] and between < 0.12

    def _over(self, table: str, xy) -> bool:
        """Whether the point ``xy`` lies above the top of ``table`` (the map's footprint)."""
        x0, y0, x1, y1 = self.sim.world.footprints[table]
        return bool(x0 < xy[0] < x1 and y0 < xy[1] < y1)

    def _door_open(self) -> bool:
        """The door's leaf seen swung away from the wall's plane."""
        return bool(self._to_world(self.seen["door"])[0] > WALL_X + 0.3)

    def _torso(self):
        return {n: float(self.q[i]) for n, i in self.torso_index.items()}

    # -- the stability level's components ---------------------------------------------------------------------------
    def _subgoal(self):
        goal, mode = plan.decode(self.plan.goal if self.plan.goal is not None else 0)
        if goal == "goal" and not self._door_open():
            goal = "door"  # (a shut door: the route ends in front of it)
        return goal, mode

    def _standing_at(self, goal) -> bool:
        """Standing (not stepping) at the goal's stance: at the last waypoint of the route to it, or held there for
        the arms."""
        if self._held_still:
            return True
        close = AT_STANCE_M if self._reaims < REAIMS else NEAR_M
        return (self.walker.mode == "stand" and self.route_goal == goal and len(self.route) == 1
                and np.hypot(*(self.st.pelvis[:2] - STANCES[goal])) < close)

    def expected_contact(self):
        return self.walker.expected_contact()

    def perceive(self, prop, st, time):
        self.st, self.q = st, np.asarray(prop.q, float)
        self.seen = {"box": self.sim.see("box"), "door": self.sim.see("door_leaf"),
                     "button": self.sim.see("door_button")}  # (the head camera, this tick)
        self.gripping = self._grip()

    def arms(self, prop, st, time):
        goal, mode = self._subgoal()
        box = self.seen["box"]
        table = None
        if goal in TABLES:  # (its top's height and its near edge, from the map and the believed pelvis pose)
            x0 = self.sim.world.footprints[goal][0]
            table = self._to_pelvis([x0, STANCES[goal][1], TABLE_HEIGHT])[[2, 0]]
        button = (self.seen["button"] + self.st.R.T @ [-BUTTON_HALF_DEPTH, 0.0, 0.0], self.st.R.T @ np.array([-1.0, 0.0, 0.0]))
        return self.hands.update(time, mode, self._standing_at(goal), self.q[self.arm_index], self._torso(), box, table,
                                 BOX_SIZE[2], button, self.gripping)

    def legs(self, prop, st, first, arms, time):
        walker = self.walker
        if arms is not None:
            walker.set_arms(dict(zip(self.hands.reacher.joints, arms)))
        goal, _ = self._subgoal()
        if self.hands.busy(time):  # (standing still, where the feet are, while the arms grasp, put down or press)
            if not self._held_still:
                walker.set_target(*walker.plan.midpoint(), 0.0)
                self._held_still = True
        elif self._held_still:
            self._held_still = False
            self.route_goal = None  # (then the route from here)
        elif goal != self.route_goal:
            mapped = {name: f for name, f in self.sim.world.footprints.items() if name != "door" or not self._door_open()}
            clearance = [CLEARANCE["top" if name in TABLES else "leg" if "_leg" in name else "wall"] for name in mapped]
            start = np.asarray(st.pelvis[:2], float)
            backing = [start + [-BACK_OFF_M, 0.0]] if self._at_a_table(start) else []  # (back out, then turn)
            self.route = backing + plan_route(backing[0] if backing else start, STANCES[goal], list(mapped.values()), clearance)
            self.route_goal, self._reaims = goal, 0
            self._aim()
        elif len(self.route) > 1 and np.hypot(*(st.pelvis[:2] - self.route[0])) < WAYPOINT_M:
            self.route.pop(0)
            self._aim()
        elif len(self.route) == 1 and walker.initialised and not self._offset_aimed:
            self._aim()
        elif (len(self.route) == 1 and walker.mode == "stand" and self._reaims < REAIMS
              and np.hypot(*(st.pelvis[:2] - self.route[0])) > AT_STANCE_M):
            self._aim()  # (stood short of the stance, the pelvis leaning with the load: once more, from here)
            self._reaims += 1
        cmd = walker.act(prop, st, first)
        self.trace.append((time, *self.sim.pelvis_position()[:2], *st.pelvis[:2], self.plan.goal or 0))
        return Command(cmd.q, cmd.dq, cmd.tau, cmd.kd, walker.planned_zmp, cmd.period)

    @staticmethod
    def _at_a_table(xy) -> bool:
        return any(np.hypot(*(xy - STANCES[t])) < NEAR_M for t in TABLES)

    def _aim(self):
        """The walker's target: the next waypoint; the last, the stance, shifted by the feet's midpoint's offset
        from the pelvis (the walker stands its feet on its target; the pelvis, leaning with a load, is off it)."""
        if len(self.route) > 1:
            self.walker.set_target(*self.route[0], None)
            return
        self._offset_aimed = self.walker.initialised
        offset = self.walker.plan.midpoint() - self.st.pelvis[:2] if self.walker.initialised else np.zeros(2)
        self.walker.set_target(*(self.route[0] + offset), 0.0)

    # -- the end ----------------------------------------------------------------------------------------------------
    def _box_on_table2(self, sim) -> bool:
        """Ground truth, for the summary only: the box's centre above table 2's top, the box touching the top and
        nothing of the robot (resting on the table, however it lies)."""
        if not self._over("table2", sim.data.body("box").xpos):
            return False
        m, d = sim.model, sim.data
        box, top = m.geom("box").id, m.geom("table2_top").id
        touching = {int(c.geom2 if c.geom1 == box else c.geom1) for c in d.contact[:d.ncon] if box in (c.geom1, c.geom2)}
        robot = {g for g in touching if m.geom_bodyid[g] != 0 and m.body(m.geom_bodyid[g]).rootid[0] == m.body("pelvis").rootid[0]}
        return top in touching and not robot

    def _success(self, sim) -> bool:
        return self._box_on_table2(sim) and np.hypot(*(sim.pelvis_position()[:2] - STANCES["goal"])) <= SUCCESS_RADIUS

    def after_step(self, sim) -> bool:
        if sim.data.time % 0.04 < sim.dt:  # (ground-truth events for the summary, at 25 Hz)
            box = sim.data.body("box").xpos
            if "box_lifted_s" not in self.events and box[2] > TABLE_HEIGHT + BOX_SIZE[2] / 2 + 0.05:
                self.events["box_lifted_s"] = round(sim.time, 2)
            if "box_on_table2_s" not in self.events and self._box_on_table2(sim):
                self.events["box_on_table2_s"] = round(sim.time, 2)
            if "box_on_floor_s" not in self.events and box[2] < 0.5:
                self.events["box_on_floor_s"] = round(sim.time, 2)
            opened = sim.mechanism_status().get("door_button_pressed_at_s")
            if opened is not None:
                self.events.setdefault("button_pressed_s", round(opened, 2))
            if self._success(sim):
                self.done_at = sim.time if self.done_at is None else self.done_at
                self.events.setdefault("at_goal_s", round(sim.time, 2))
            else:
                self.done_at = None
        return not (self.done_at is not None and sim.time - self.done_at >= SETTLE_TIME)

    def finish(self, sim, episode):
        success = self._success(sim)
        _plot(self.plan.timeline, self.trace, episode.out)
        times = np.arange(len(self.plan.timeline)) * 2.0
        timeline = [{"t_s": float(t), **row} for t, row in zip(times, self.plan.timeline)]
        return success, dict(planner=self.planner, events=self.events,
                             time_to_complete_s=self.events.get("at_goal_s") if success else None,
                             final_pelvis=[round(float(v), 3) for v in sim.pelvis_position()],
                             box=[round(float(v), 3) for v in sim.data.body("box").xpos],
                             arm_motions=[list(row) for row in self.hands.log], subgoal_timeline=timeline)


def _plot(timeline, trace, out) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    if timeline:
        t = np.arange(len(timeline)) * 2.0
        goals = [plan.SUBGOALS.index(row["goal"]) for row in timeline]
        axes[0].step(t, goals, where="post", color="k", label="sub-goal chosen")
        for k, m in enumerate(("box_in_hands", "box_on_table", "door_open")):
            axes[0].plot(t, [row["observed"][m] + 12.5 + 1.5 * k for row in timeline], ".-", lw=0.8, label=f"seen: {m}")
        axes[0].set_yticks(range(len(plan.SUBGOALS)), plan.SUBGOALS, fontsize=7)
        axes[0].set(xlabel="time (s)", title="the plan: the planning level's sub-goal every 2 s")
        axes[0].legend(fontsize=7, loc="lower right")
    if trace:
        a = np.array(trace)
        axes[1].plot(a[:, 1], a[:, 2], label="pelvis (simulator)")
        axes[1].plot(a[:, 3], a[:, 4], "--", label="pelvis (belief)")
    from aihgm.worlds.box_door import footprints

    for name, (x0, y0, x1, y1) in footprints().items():
        axes[1].add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.6" if name != "door" else "tab:brown", alpha=0.5))
    for name, (x, y) in STANCES.items():
        axes[1].plot(x, y, "g+")
        axes[1].text(x, y, f" {name}", fontsize=7)
    axes[1].set(xlabel="x (m)", ylabel="y (m)", title="the walk", aspect="equal")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "plan.png", dpi=100)
    plt.close(fig)


def add_arguments(parser) -> None:
    parser.add_argument("--planner", default="efe", choices=PLANNERS,
                        help="efe: expected free energy on the planning level's model (default); dqn: the trained "
                             "Double DQN; random: a random sub-goal every 2 s")
    parser.add_argument("--spawn", default="start", choices=SPAWNS,
                        help="where the robot starts: the world's start (default), at table 1, or at the door with the "
                             "box already on table 2")


def from_options(options: dict) -> BoxDoor:
    return BoxDoor(options.get("planner") or "efe", options.get("spawn") or "start")
