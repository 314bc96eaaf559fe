"""``box-door`` (task 1): carry a box from table 1 to table 2, press the button that opens the door, walk through.

Layout from the paper's release (world frame, metres; the robot starts at (0.2, 0) facing +x):

- table 1 centred at (1.25, 0.5), table 2 at (3.25, −0.5): tops 1.2 × 1.4 m at 0.9 m (the release's box test
  implies tops of 0.9–0.95 m; sizes are ours);
- the box, 0.3 × 0.3 × 0.2 m and 2 kg (ours), on table 1 at (0.8, 0, 1.0);
- middle goal (2.5, −0.5), final goal (6.4, −2.0);
- a wall at x = 5.0 with a doorway centred at y = −2.0; the door leaf 1.4 × 0.05 × 1.9 m hangs on a vertical hinge
  at y = −2.7 and swings away from the robot (to 120°, 3° per 25 Hz tick) once the button is pressed;
- the button on the wall to the right of the doorway, at (4.95, −2.95, 1.1), a spring-loaded push button
  (pressed when pushed in by 5 mm — a physical press, where the release used a 5 cm proximity test);
- perturbations: obstacles at (4.0, −1.7), (4.8, −2.4), (4.5, −1.5); the incline at x 1.375–2.875, y −1 as in the
  release; the glass plate in front of the door at (4.4, −2.0).
"""

from __future__ import annotations

import mujoco
import numpy as np

from aihgm.body.valkyrie_mjcf import WORLD_CONAFFINITY, WORLD_CONTYPE
from aihgm.worlds.mechanisms import ButtonDoor
from aihgm.worlds.perturbations import Layout, Perturbation, apply_to_spec, robot_spec
from aihgm.worlds.scene import add_button, add_floor, add_free_box, add_static_box, add_table
from aihgm.worlds.world import World

LAYOUT = Layout(obstacles=((4.0, -1.7), (4.8, -2.4), (4.5, -1.5)), incline_start=(1.0, -1.0), glass_centre=(4.4, -2.0))
WALL_X, DOOR_Y, DOOR_WIDTH, DOOR_HEIGHT, HINGE_Y = 5.0, -2.0, 1.4, 1.9, -2.7
BOX_SIZE, BOX_MASS = (0.3, 0.3, 0.2), 2.0
TABLES, TABLE_TOP, TABLE_HEIGHT = {"table1": (1.25, 0.5), "table2": (3.25, -0.5)}, (1.2, 1.4), 0.9


def _add_wall_and_door(spec: mujoco.MjSpec) -> None:
    wall = spec.worldbody.add_body(name="wall", pos=[WALL_X, 0, 0])
    thick, height = 0.1, 2.2
    right_end, left_start = HINGE_Y - 0.05, DOOR_Y + DOOR_WIDTH / 2 + 0.02
    for name, y0, y1 in (("wall_right", -5.0, right_end), ("wall_left", left_start, 1.5)):
        add_static_box(wall, name, (thick, y1 - y0, height), (0, (y0 + y1) / 2, height / 2), rgba=(0.75, 0.72, 0.68, 1))
    add_static_box(wall, "door_lintel", (thick, left_start - right_end, height - DOOR_HEIGHT - 0.02),
                   (0, (right_end + left_start) / 2, (height + DOOR_HEIGHT + 0.02) / 2), rgba=(0.75, 0.72, 0.68, 1))
    door = spec.worldbody.add_body(name="door", pos=[WALL_X + 0.075, HINGE_Y, 0.01])  # hinge behind the wall plane
    hinge = door.add_joint(name="door_hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1], range=[-np.deg2rad(125), 0.0])
    hinge.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    hinge.damping = np.array([20.0, 0.0, 0.0])
    leaf = door.add_geom(name="door_leaf", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.025, DOOR_WIDTH / 2 - 0.01, DOOR_HEIGHT / 2],
                         pos=[0, DOOR_WIDTH / 2, DOOR_HEIGHT / 2], mass=20.0, rgba=[0.45, 0.3, 0.2, 1])
    leaf.contype, leaf.conaffinity = WORLD_CONTYPE, WORLD_CONAFFINITY
    spec.add_actuator(name="door_motor", target="door_hinge", trntype=mujoco.mjtTrn.mjTRN_JOINT,
                      gaintype=mujoco.mjtGain.mjGAIN_FIXED, biastype=mujoco.mjtBias.mjBIAS_AFFINE,
                      gainprm=[2000.0] + [0] * 9, biasprm=[0, -2000.0, -300.0] + [0] * 7)
    add_button(spec.worldbody, "door_button", (WALL_X - 0.07, -2.95, 1.1), normal_axis="x", direction=-1.0)


def build(perturbations: list[Perturbation]) -> World:
    spec = robot_spec(perturbations)
    spec.modelname = "box_door"
    add_floor(spec)
    for name, xy in TABLES.items():
        add_table(spec, name, xy, TABLE_TOP, TABLE_HEIGHT)
    add_free_box(spec, "box", BOX_SIZE, (0.8, 0.0, TABLE_HEIGHT + BOX_SIZE[2] / 2), BOX_MASS, friction=2.0, rigid=True)
    _add_wall_and_door(spec)
    for name, xy in (("middle_goal", (2.5, -0.5)), ("final_goal", (6.4, -2.0))):
        spec.worldbody.add_site(name=name, pos=[*xy, 0.005], size=[0.25, 0.002, 0], type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                                rgba=[0.1, 0.8, 0.3, 0.4])
    mechanisms = [ButtonDoor(), *apply_to_spec(spec, LAYOUT, perturbations)]
    places = {"table1": (1.25, 0.5, 0.9), "table2": (3.25, -0.5, 0.9), "middle_goal": (2.5, -0.5), "final_goal": (6.4, -2.0),
              "door": (WALL_X, DOOR_Y), "button": (WALL_X - 0.07, -2.95, 1.1)}
    return World("box-door", spec, start=(0.2, 0.0, 0.0), places=places, mechanisms=mechanisms,
                 perturbations=list(perturbations), footprints=footprints())


def footprints() -> dict[str, tuple[float, float, float, float]]:
    """The robot's map: the tables' tops and legs (``NAME_leg0``…), the wall on either side of the doorway, and the
    doorway while the door is shut (``door``)."""
    out = {}
    for name, (x, y) in TABLES.items():
        hx, hy = TABLE_TOP[0] / 2, TABLE_TOP[1] / 2
        out[name] = (x - hx, y - hy, x + hx, y + hy)
        for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
            cx, cy = x + sx * (hx - 0.06), y + sy * (hy - 0.06)
            out[f"{name}_leg{i}"] = (cx - 0.03, cy - 0.03, cx + 0.03, cy + 0.03)
    x0, x1 = WALL_X - 0.05, WALL_X + 0.05
    out["wall_right"] = (x0, -5.0, x1, HINGE_Y - 0.05)
    out["wall_left"] = (x0, DOOR_Y + DOOR_WIDTH / 2 + 0.02, x1, 1.5)
    out["door"] = (x0, HINGE_Y - 0.05, x1 + 0.1, DOOR_Y + DOOR_WIDTH / 2 + 0.02)
    return out
