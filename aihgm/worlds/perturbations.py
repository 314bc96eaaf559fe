"""Declared perturbations, by name: each is a parameter of the world it is applied to.

    obstacles              three free 5 kg boxes, 0.25 m cubes with cardboard friction 0.5, in the robot's path
                           (in front of the door in ``box-door``)
    push=J[,from=S][,at=T] the seed's pelvis push with impulse parameter J N·s (impulse 2J/3), from the
                           front/back/left/right, starting at T s (``at=random``: a time drawn uniformly from the
                           task's push window, :meth:`aihgm.robot.runner.Task.push_window`, by the run's seed)
    incline=DEG            an up-then-down ramp of two planks pitched ±DEG
    glass=MU               a 2 mm low-friction plate (default MU 0.3) in the path
    amputate=right|left    the foot removed: the shank stump touches the ground
    load=KG                a carried load: KG split between the hands, each half a 0.2 m cube of uniform density
                           held rigidly at the palm (the grasp is not simulated; the load touches nothing)
    noise=SIGMA[,velocity=SIGMA_V]  every sensor's noise: the joint encoders' white noise SIGMA rad (world
                           default 0.001), the joint velocity sensors' SIGMA_V rad/s (default 0.01·SIGMA/0.001, the
                           world default 0.01 scaled alike), and every other sensor's white noise and bias (IMUs,
                           foot F/T) scaled by SIGMA/0.001 from :class:`~aihgm.sim.sensors.SensorNoise`'s defaults;
                           noise=0 makes every sensor exact

Everything is found by name, never by index: amputation deletes bodies, joints, sensors and actuators.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import mujoco
import numpy as np

from aihgm.body.valkyrie_mjcf import valkyrie_spec
from aihgm.sim.sensors import SensorNoise
from aihgm.worlds.mechanisms import PelvisPush
from aihgm.worlds.scene import add_free_box, add_static_box, quat_about

OBSTACLE_MASS = 5.0
OBSTACLE_SIZE = (0.25, 0.25, 0.25)
RAMP_LENGTH, RAMP_THICKNESS, RAMP_WIDTH = 0.75, 0.04, 1.0
GLASS_SIZE = (1.0, 1.0, 0.05)  # a slab sunk into the floor ...
GLASS_PROUD = 0.002  # ... standing 2 mm proud: the test is its friction, not a step
# (A thin free-standing box is a contact artefact in MuJoCo: a sole corner that sinks past half its thickness
# gets its normal flipped and wedges; measured −0.7 to −1.8 kN on the foot's F/T with a 2 mm box.)
LOAD_SIZE = 0.2  # m, edge of each hand's half of a carried load
MAX_LOAD = 20  # kg
OBSTACLE_FRICTION = 0.5  # cardboard on the floor; with priority, so the floor's 1.5 does not win


@dataclass(frozen=True)
class Perturbation:
    name: str
    value: float | str | None = None
    options: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"name": self.name, "value": self.value, **self.options}


@dataclass(frozen=True)
class Layout:
    """Where a world puts each perturbation (world frame): the path the robot takes through it."""

    obstacles: tuple[tuple[float, float], ...]
    incline_start: tuple[float, float]  # (x, y) of the foot of the up ramp; ramps rise along +x
    glass_centre: tuple[float, float]


def _number(name: str, text: str | None, default: float | None = None) -> float:
    if text is None or text == "":
        if default is None:
            raise ValueError(f"perturbation {name!r} needs a value: {name}=NUMBER")
        return default
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"perturbation {name!r}: {text!r} is not a number") from None
    if not np.isfinite(value):
        raise ValueError(f"perturbation {name!r}: value must be finite, got {text!r}")
    return value


def parse_perturbation(text: str) -> Perturbation:
    """Parse ``NAME[=VALUE][,KEY=VALUE]...`` into a :class:`Perturbation`, with a clear error for bad input."""
    head, *rest = text.split(",")
    name, _, value = head.partition("=")
    name = name.strip()
    options = {}
    for item in rest:
        key, sep, val = item.partition("=")
        if not sep:
            raise ValueError(f"perturbation {name!r}: option {item!r} must be KEY=VALUE")
        options[key.strip()] = val.strip()
    if name == "obstacles":
        if value or options:
            raise ValueError("perturbation 'obstacles' takes no value")
        return Perturbation("obstacles")
    if name == "push":
        impulse = _number(name, value)
        if impulse <= 0:
            raise ValueError(f"perturbation 'push': impulse parameter must be positive, got {impulse}")
        side = options.pop("from", "front")
        if side not in PelvisPush.DIRECTIONS:
            raise ValueError(f"perturbation 'push': from={side!r}; choose one of {', '.join(PelvisPush.DIRECTIONS)}")
        at = options.pop("at", None)
        if at != "random":  # (``at=random``: the runner draws the time during the task from the run's seed)
            at = _number("push at", at, 2.0)
            if at < 0:
                raise ValueError(f"perturbation 'push': at={at:g} must be a time >= 0 s, or random")
        if options:
            raise ValueError(f"perturbation 'push': unknown options {sorted(options)}; known: from, at")
        return Perturbation("push", impulse, {"from": side, "at": at})
    if name == "noise":
        sigma = _number(name, value)
        default = SensorNoise()
        velocity = _number("noise velocity", options.pop("velocity", None), default.velocity * (sigma / default.encoder))
        if options:
            raise ValueError(f"perturbation 'noise': unknown options {sorted(options)}; known: velocity")
        if not 0 <= sigma <= 0.1 or not 0 <= velocity <= 1.0:
            raise ValueError(f"perturbation 'noise': encoder noise must be in [0, 0.1] rad and velocity noise in [0, 1] rad/s, "
                             f"got {sigma} and {velocity}")
        return Perturbation("noise", sigma, {"velocity": velocity})
    if options:
        raise ValueError(f"perturbation {name!r} takes no options, got {sorted(options)}")
    if name == "incline":
        degrees = _number(name, value)
        if not 0 < abs(degrees) <= 20:
            raise ValueError(f"perturbation 'incline': slope must be in (0, 20] degrees, got {degrees}")
        return Perturbation("incline", degrees)
    if name == "glass":
        mu = _number(name, value, 0.3)
        if not 0 < mu <= 2:
            raise ValueError(f"perturbation 'glass': friction must be in (0, 2], got {mu}")
        return Perturbation("glass", mu)
    if name == "amputate":
        if value not in ("right", "left"):
            raise ValueError(f"perturbation 'amputate': choose right or left, got {value!r}")
        return Perturbation("amputate", value)
    if name == "load":
        kg = _number(name, value)
        if not 0 < kg <= MAX_LOAD:
            raise ValueError(f"perturbation 'load': mass must be in (0, {MAX_LOAD}] kg, got {kg}")
        return Perturbation("load", kg)
    raise ValueError(f"unknown perturbation {name!r}; known: obstacles, push=J, incline=DEG, glass=MU, amputate=right|left, "
                     "noise=SIGMA, load=KG")


def declared_sensor_noise(p: Perturbation) -> SensorNoise:
    """The sensors' noise that ``noise=SIGMA[,velocity=SIGMA_V]`` declares: the encoders' white noise SIGMA, the
    velocity sensors' SIGMA_V, every other channel (white noise and bias) the default times SIGMA/0.001."""
    default = SensorNoise()
    scaled = default.scaled(float(p.value) / default.encoder)
    return dataclasses.replace(scaled, encoder=float(p.value), velocity=float(p.options.get("velocity", scaled.velocity)))


def add_obstacles(spec: mujoco.MjSpec, layout: Layout) -> None:
    for i, (x, y) in enumerate(layout.obstacles):
        body = add_free_box(spec, f"obstacle{i}", OBSTACLE_SIZE, (x, y, OBSTACLE_SIZE[2] / 2), OBSTACLE_MASS,
                            rgba=(0.9, 0.7, 0.1, 1), friction=OBSTACLE_FRICTION)
        body.geoms[0].priority = 1


def add_incline(spec: mujoco.MjSpec, layout: Layout, degrees: float) -> None:
    """Two planks, up at +θ then down at −θ, their top faces meeting at the crest (bottoms sunk in the floor)."""
    theta = np.deg2rad(degrees)
    x0, y = layout.incline_start
    a, h = RAMP_LENGTH / 2, RAMP_THICKNESS / 2
    rise, run = 2 * a * np.sin(theta), 2 * a * np.cos(theta)
    # Top-face centre of the up plank at (x0 + a cosθ, a sinθ); the box centre lies h below along the face normal.
    up_centre = (x0 + a * np.cos(theta) + h * np.sin(theta), y, a * np.sin(theta) - h * np.cos(theta))
    down_centre = (x0 + run + a * np.cos(theta) - h * np.sin(theta), y, rise - a * np.sin(theta) - h * np.cos(theta))
    size = (RAMP_LENGTH, RAMP_WIDTH, RAMP_THICKNESS)
    add_static_box(spec.worldbody, "ramp_up", size, up_centre, rgba=(0.5, 0.55, 0.5, 1), quat=quat_about("y", -theta))
    add_static_box(spec.worldbody, "ramp_down", size, down_centre, rgba=(0.45, 0.5, 0.45, 1), quat=quat_about("y", theta))


def add_glass(spec: mujoco.MjSpec, layout: Layout, mu: float) -> None:
    """A thin plate whose friction ``mu`` wins over the foot's (``priority``), since MuJoCo otherwise takes the max."""
    x, y = layout.glass_centre
    add_static_box(spec.worldbody, "glass", GLASS_SIZE, (x, y, GLASS_PROUD - GLASS_SIZE[2] / 2), rgba=(0.6, 0.8, 0.95, 0.6),
                   friction=mu, priority=1)


def _subtree(body) -> list:
    out, stack = [], [body]
    while stack:
        b = stack.pop()
        out.append(b)
        stack.extend(b.bodies)
    return out


def amputate(spec: mujoco.MjSpec, side: str) -> list[str]:
    """Delete the foot (``{side}Foot`` and everything below it) with its joint, actuator and sensors.

    Names are collected first, then each element is looked up afresh and deleted (deleting while iterating the spec,
    or through a handle taken before other deletions, crashes). Returns the deleted bodies' names.
    """
    foot = spec.body(f"{side}Foot")
    if foot is None:
        raise ValueError(f"amputate: the model has no body {side}Foot")
    bodies = _subtree(foot)
    body_names = [b.name for b in bodies]
    joints = {j.name for b in bodies for j in b.joints}
    sites = {s.name for b in bodies for s in b.sites}
    sensors = [s.name for s in spec.sensors if s.objname in joints | sites | set(body_names)]
    actuators = [a.name for a in spec.actuators if a.target in joints]
    for name in sensors:
        spec.delete(spec.sensor(name))
    for name in actuators:
        spec.delete(spec.actuator(name))
    spec.delete(spec.body(f"{side}Foot"))
    return body_names


def carry_load(spec: mujoco.MjSpec, kg: float) -> None:
    """Attach half of ``kg`` to each hand: a body at the hand site with a collision-free box of the load's inertia."""
    half = kg / 2.0
    for side in ("left", "right"):
        site = spec.site(f"{side}_hand")
        if site is None:
            raise ValueError(f"load: the model has no site {side}_hand")
        hand = site.parent
        load = hand.add_body(name=f"{side}_load", pos=site.pos, mass=half,
                             inertia=[half * LOAD_SIZE**2 / 6.0] * 3, explicitinertial=True)
        load.add_geom(name=f"{side}_load", type=mujoco.mjtGeom.mjGEOM_BOX, size=[LOAD_SIZE / 2] * 3,
                      contype=0, conaffinity=0, mass=0.0, rgba=[0.8, 0.6, 0.3, 0.6])


def robot_spec(perturbations: list[Perturbation]) -> mujoco.MjSpec:
    """The robot's spec with the body's changes (amputation, a carried load) applied, before any scenery is added.

    Amputation must come first: in mujoco 4.0.0 deleting a body from a spec that already holds textures and
    materials corrupts the heap.
    """
    spec = valkyrie_spec()
    for p in perturbations:
        if p.name == "amputate":
            amputate(spec, str(p.value))
        elif p.name == "load":
            carry_load(spec, float(p.value))
    return spec


def apply_to_spec(spec: mujoco.MjSpec, layout: Layout, perturbations: list[Perturbation]) -> list:
    """Edit the world for each perturbation of the surroundings; return the run-time mechanisms (pushes)."""
    mechanisms = []
    for p in perturbations:
        if p.name == "obstacles":
            add_obstacles(spec, layout)
        elif p.name == "incline":
            add_incline(spec, layout, float(p.value))
        elif p.name == "glass":
            add_glass(spec, layout, float(p.value))
        elif p.name == "push":
            at = p.options["at"]
            mechanisms.append(PelvisPush(float(p.value), start_time=None if at == "random" else at, from_side=p.options["from"]))
    return mechanisms
