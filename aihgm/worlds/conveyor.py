"""``conveyor`` (task 3): take a box off belt 1, put it on belt 2, press the button that starts belt 2.

Both belts run along −y in front of the robot (which starts at the origin facing +x), their tops 0.8 m high and
0.5 m wide: belt 1 from y = +2.0 to +0.3 (running from the start, carrying the box to an end stop), belt 2 from
y = −0.3 to −2.3 (stopped until its button, on a 0.9 m post at (0.55, −0.55), is pressed).
The button sits on top of the post and is pressed downwards. A belt is a row of rollers (radius 0.04 m, every 0.1 m) on hinges turned by velocity motors at speed/radius: the
box rides on a moving surface by friction, nothing is teleported. Perturbations: the glass plate lies under the
robot's feet (the task is done standing and turning), obstacles beside the belts.
"""

from __future__ import annotations

import mujoco
import numpy as np

from aihgm.worlds.mechanisms import RollerBelt
from aihgm.worlds.perturbations import Layout, Perturbation, apply_to_spec, robot_spec
from aihgm.worlds.scene import _world_contact, add_button, add_floor, add_free_box, add_static_box
from aihgm.worlds.world import World

BELT_X, BELT_WIDTH, BELT_TOP, ROLLER_RADIUS, ROLLER_PITCH, BELT_SPEED = 0.95, 0.5, 0.8, 0.04, 0.1, 0.2
BELTS = {"belt1": (2.0, 0.3), "belt2": (-0.3, -2.3)}  # y where the box gets on, y where it leaves
BOX_SIZE, BOX_MASS = (0.3, 0.3, 0.2), 2.0
LAYOUT = Layout(obstacles=((0.55, 0.9), (0.55, -1.0), (-0.6, 0.5)), incline_start=(-2.0, 0.0), glass_centre=(0.0, 0.0))


def _add_belt(spec: mujoco.MjSpec, name: str, y_from: float, y_to: float) -> list[str]:
    length = abs(y_from - y_to)
    centre = (y_from + y_to) / 2
    frame = spec.worldbody.add_body(name=name, pos=[BELT_X, centre, 0])
    axle_z = BELT_TOP - ROLLER_RADIUS
    add_static_box(frame, f"{name}_frame", (BELT_WIDTH + 0.1, length + 0.1, axle_z - 0.05), (0, 0, (axle_z - 0.05) / 2),
                   rgba=(0.3, 0.3, 0.33, 1))
    for side in (-1, 1):  # side rails keep the box on the belt
        add_static_box(frame, f"{name}_rail{side:+d}", (0.02, length + 0.1, 0.12), (side * (BELT_WIDTH / 2 + 0.04), 0, BELT_TOP + 0.02),
                       rgba=(0.5, 0.5, 0.55, 1))
    stop_y = np.sign(y_to - y_from) * (length / 2 + 0.03)
    if name == "belt1":
        add_static_box(frame, f"{name}_end_stop", (BELT_WIDTH, 0.03, 0.1), (0, stop_y, BELT_TOP + 0.05), rgba=(0.8, 0.2, 0.2, 1))
    actuators = []
    n = int(length / ROLLER_PITCH)
    for i in range(n):
        y = -length / 2 + (i + 0.5) * length / n
        roller = frame.add_body(name=f"{name}_roller{i}", pos=[0, y, axle_z])
        roller.add_joint(name=f"{name}_roller{i}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[1, 0, 0])
        geom = roller.add_geom(name=f"{name}_roller{i}", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[ROLLER_RADIUS, BELT_WIDTH / 2, 0],
                               quat=[0.7071068, 0, 0.7071068, 0], mass=1.0, rgba=[0.6, 0.6, 0.62, 1])
        _world_contact(geom, 1.5)
        spec.add_actuator(name=f"{name}_roller{i}", target=f"{name}_roller{i}", trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          gaintype=mujoco.mjtGain.mjGAIN_FIXED, biastype=mujoco.mjtBias.mjBIAS_AFFINE,
                          gainprm=[30.0] + [0] * 9, biasprm=[0, 0, -30.0] + [0] * 7)
        actuators.append(f"{name}_roller{i}")
    return actuators


def build(perturbations: list[Perturbation]) -> World:
    spec = robot_spec(perturbations)
    spec.modelname = "conveyor"
    add_floor(spec)
    rollers = {name: _add_belt(spec, name, *ends) for name, ends in BELTS.items()}
    add_free_box(spec, "box", BOX_SIZE, (BELT_X, 1.7, BELT_TOP + BOX_SIZE[2] / 2 + 0.002), BOX_MASS, friction=2.0, rigid=True)
    post = spec.worldbody.add_body(name="button_post", pos=[0.55, -0.55, 0])
    add_static_box(post, "button_post", (0.08, 0.08, 0.9), (0, 0, 0.45), rgba=(0.3, 0.3, 0.33, 1))
    add_button(spec.worldbody, "belt2_button", (0.55, -0.55, 0.92), normal_axis="z", direction=1.0)  # pressed downwards
    # Belt 1 runs from the start (the box arrives); belt 2 waits for its button. Positive roller speed moves boxes −y.
    mechanisms = [RollerBelt("belt1", rollers["belt1"], ROLLER_RADIUS, BELT_SPEED, running=True),
                  RollerBelt("belt2", rollers["belt2"], ROLLER_RADIUS, BELT_SPEED, running=False, start_button="belt2_button_slide"),
                  *apply_to_spec(spec, LAYOUT, perturbations)]
    places = {"belt1_pick": (BELT_X, BELTS["belt1"][1] + 0.2, BELT_TOP), "belt2_place": (BELT_X, BELTS["belt2"][0] - 0.3, BELT_TOP),
              "button": (0.55, -0.55, 0.92)}
    return World("conveyor", spec, start=(0.0, 0.0, 0.0), places=places, mechanisms=mechanisms, perturbations=list(perturbations))
