"""Scene building blocks shared by the worlds: the floor, light, static boxes and free objects, all via MjSpec.

World geometry uses the world collision bits of :mod:`aihgm.body.valkyrie_mjcf` so that it touches the robot and
other objects, while the robot never collides with itself.
"""

from __future__ import annotations

import mujoco
import numpy as np

from aihgm.body.valkyrie_mjcf import ROBOT_CONTYPE, WORLD_CONAFFINITY, WORLD_CONTYPE

FLOOR_FRICTION = 1.5  # the paper's foot/ground friction
PRELOAD_M = 0.01  # button spring compression at rest


def _world_contact(geom, friction=None):
    geom.contype, geom.conaffinity = WORLD_CONTYPE, WORLD_CONAFFINITY
    if friction is not None:
        geom.friction = [friction, 0.005, 0.0001]
    return geom


def add_floor(spec: mujoco.MjSpec, size: float = 30.0) -> None:
    texture = spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                               rgb1=[0.32, 0.36, 0.42], rgb2=[0.26, 0.3, 0.36], width=512, height=512)
    spec.add_material(name="grid", textures=["", "grid"], texrepeat=[1, 1], texuniform=True)
    floor = spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[size, size, 0.05], material="grid")
    _world_contact(floor, FLOOR_FRICTION)
    spec.worldbody.add_light(name="sun", pos=[0, 0, 6], dir=[0.2, 0.1, -1], diffuse=[0.8, 0.8, 0.8], castshadow=True)
    spec.worldbody.add_light(name="fill", pos=[-4, 4, 5], dir=[1, -1, -1], diffuse=[0.3, 0.3, 0.3], castshadow=False)
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]


def quat_about(axis: str, angle: float) -> list[float]:
    """Unit quaternion (w, x, y, z) of a rotation by ``angle`` about a principal axis."""
    v = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}[axis]
    return [float(np.cos(angle / 2)), *(float(np.sin(angle / 2)) * c for c in v)]


def add_static_box(parent, name: str, size, pos, rgba=(0.6, 0.5, 0.4, 1.0), quat=(1, 0, 0, 0), friction=None, priority=0):
    """A static box fixed to ``parent`` (world furniture), ``size`` as full lengths."""
    geom = parent.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=[s / 2 for s in size], pos=list(pos),
                           quat=list(quat), rgba=list(rgba))
    geom.priority = priority
    return _world_contact(geom, friction)


TORSIONAL_FRICTION_M = 0.05  # m, a rigid box's torsional friction (a palm's soft pad of a few cm)
RIGID_SOLIMP = (0.99, 0.999, 0.001)  # a rigid object's contacts: full impedance at once (MuJoCo's default, 0.9–0.95
# over 1 mm, lets a box squeezed between two hands creep down by about 1 cm/s)


def add_free_box(spec: mujoco.MjSpec, name: str, size, pos, mass: float, rgba=(0.8, 0.45, 0.2, 1.0), friction=None,
                 rigid: bool = False):
    """A loose box with a free joint (an object the robot can carry or push). ``rigid``: its contact parameters
    (``RIGID_SOLIMP``, torsional friction, priority 1) govern its contacts with the hands, tables and floor (a box to
    be carried)."""
    body = spec.worldbody.add_body(name=name, pos=list(pos))
    body.add_freejoint(name=f"{name}_free")
    geom = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=[s / 2 for s in size], mass=mass, rgba=list(rgba))
    _world_contact(geom, friction)
    if rigid:
        geom.solimp[:3] = RIGID_SOLIMP
        geom.priority = 1
        geom.condim = 4  # torsional friction too: squeezed between two palms, the box does not spin about their axis
        geom.friction[1] = TORSIONAL_FRICTION_M
    return body


def add_table(spec: mujoco.MjSpec, name: str, centre_xy, top_size=(1.2, 1.4), height: float = 0.9, thickness: float = 0.05):
    """A static table: a top slab whose upper face is at ``height`` and four legs."""
    body = spec.worldbody.add_body(name=name, pos=[centre_xy[0], centre_xy[1], 0.0])
    add_static_box(body, f"{name}_top", (*top_size, thickness), (0, 0, height - thickness / 2), rgba=(0.55, 0.4, 0.28, 1))
    leg = 0.06
    for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        pos = (sx * (top_size[0] / 2 - leg), sy * (top_size[1] / 2 - leg), (height - thickness) / 2)
        add_static_box(body, f"{name}_leg{i}", (leg, leg, height - thickness), pos, rgba=(0.45, 0.32, 0.22, 1))
    return body


def add_button(parent, name: str, pos, normal_axis: str = "x", direction: float = -1.0, stiffness: float = 300.0):
    """A spring-loaded push button: a small box on a slide joint that a hand pushes in.

    The button sticks out of its mount along ``direction``·axis; pushing it in moves the slide joint positive. The
    spring is preloaded against the joint's limit (``PRELOAD_M`` of compression: 3 N at 300 N/m), so the button rests
    at 0 whatever its orientation and only a deliberate push moves it. A mechanism reads the joint to decide
    whether it is pressed.
    """
    axis = {"x": [1, 0, 0], "y": [0, 1, 0], "z": [0, 0, 1]}[normal_axis]
    body = parent.add_body(name=name, pos=list(pos))
    joint = body.add_joint(name=f"{name}_slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[-direction * a for a in axis],
                           range=[0.0, 0.02], stiffness=stiffness, springref=-PRELOAD_M)
    joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    joint.damping = np.array([5.0, 0.0, 0.0])
    size = [0.02 if a else 0.05 for a in axis]
    geom = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=size, mass=0.1, rgba=[0.85, 0.1, 0.1, 1])
    geom.contype, geom.conaffinity = 0, ROBOT_CONTYPE  # touched by the robot only, slides freely in its mount
    return body
