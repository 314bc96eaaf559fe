"""``penalty-kick`` (task 2): a size-5 football on the penalty spot, 11 m from a 7.32 × 2.44 m goal.

The robot starts at the origin facing +x; the spot is at (1.0, 0) and the goal line at x = 12.0 (posts at
y = ±3.66, inner edges). The ball (0.43 kg, radius 0.11 m) rolls with condim 6 (torsional and rolling
friction). The glass plate covers the run-up, from under the start to just short of the ball. A goal is scored
when the whole ball has crossed the line between the posts and under the bar.
"""

from __future__ import annotations

import mujoco

from aihgm.worlds.perturbations import Layout, Perturbation, apply_to_spec, robot_spec
from aihgm.worlds.scene import _world_contact, add_floor, add_static_box
from aihgm.worlds.world import World

SPOT, GOAL_LINE_X, GOAL_WIDTH, GOAL_HEIGHT = (1.0, 0.0), 12.0, 7.32, 2.44
BALL_MASS, BALL_RADIUS, POST_RADIUS = 0.43, 0.11, 0.06
LAYOUT = Layout(obstacles=((0.6, 0.5), (0.6, -0.5), (1.6, 0.6)), incline_start=(-1.5, 0.0), glass_centre=(0.4, 0.0))


def ball_in_goal(ball_position) -> bool:
    x, y, z = ball_position
    return bool(x > GOAL_LINE_X + BALL_RADIUS and abs(y) < GOAL_WIDTH / 2 and z < GOAL_HEIGHT)


def _add_goal(spec: mujoco.MjSpec) -> None:
    goal = spec.worldbody.add_body(name="goal", pos=[GOAL_LINE_X + POST_RADIUS, 0, 0])
    white = [0.95, 0.95, 0.95, 1]
    for name, y in (("post_left", GOAL_WIDTH / 2 + POST_RADIUS), ("post_right", -GOAL_WIDTH / 2 - POST_RADIUS)):
        post = goal.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[POST_RADIUS, GOAL_HEIGHT / 2 + POST_RADIUS, 0],
                             pos=[0, y, GOAL_HEIGHT / 2 + POST_RADIUS], rgba=white)
        _world_contact(post)
    bar = goal.add_geom(name="crossbar", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[POST_RADIUS, GOAL_WIDTH / 2 + 2 * POST_RADIUS, 0],
                        pos=[0, 0, GOAL_HEIGHT + POST_RADIUS], quat=[0.7071068, 0.7071068, 0, 0], rgba=white)
    _world_contact(bar)
    net = (0.8, 0.8, 0.8, 0.35)
    add_static_box(goal, "net_back", (0.02, GOAL_WIDTH + 0.3, GOAL_HEIGHT), (2.0, 0, GOAL_HEIGHT / 2), rgba=net)
    for name, y in (("net_left", GOAL_WIDTH / 2 + 0.15), ("net_right", -GOAL_WIDTH / 2 - 0.15)):
        add_static_box(goal, name, (2.0, 0.02, GOAL_HEIGHT), (1.0, y, GOAL_HEIGHT / 2), rgba=net)


def build(perturbations: list[Perturbation]) -> World:
    spec = robot_spec(perturbations)
    spec.modelname = "penalty_kick"
    add_floor(spec)
    spec.worldbody.add_site(name="penalty_spot", pos=[*SPOT, 0.001], size=[0.11, 0.001, 0],
                            type=mujoco.mjtGeom.mjGEOM_CYLINDER, rgba=[1, 1, 1, 1])
    ball = spec.worldbody.add_body(name="ball", pos=[*SPOT, BALL_RADIUS])
    ball.add_freejoint(name="ball_free")
    geom = ball.add_geom(name="ball", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[BALL_RADIUS, 0, 0], mass=BALL_MASS,
                         rgba=[0.95, 0.95, 0.95, 1], condim=6)
    _world_contact(geom)
    geom.friction = [0.8, 0.005, 0.001]
    geom.solref = [0.01, 0.6]  # a lively bounce
    _add_goal(spec)
    mechanisms = apply_to_spec(spec, LAYOUT, perturbations)
    places = {"penalty_spot": SPOT, "goal_centre": (GOAL_LINE_X, 0.0, GOAL_HEIGHT / 2)}
    return World("penalty-kick", spec, start=(0.0, 0.0, 0.0), places=places, mechanisms=mechanisms,
                 perturbations=list(perturbations))
