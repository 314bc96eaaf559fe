"""The task worlds, built from code with ``mujoco.MjSpec`` so that a perturbed world is a function of parameters.

    build_world("box-door", ["obstacles", "push=100,from=back"]) -> World
"""

from __future__ import annotations

from aihgm.worlds import box_door, conveyor, flat, penalty_kick
from aihgm.worlds.perturbations import Perturbation, declared_sensor_noise, parse_perturbation
from aihgm.worlds.world import World

WORLDS = {"flat": flat.build, "box-door": box_door.build, "penalty-kick": penalty_kick.build, "conveyor": conveyor.build}


def build_world(name: str, perturbations: list[str | Perturbation] = ()) -> World:
    """Build a world by name with the declared perturbations (strings like ``"incline=5"`` are parsed)."""
    if name not in WORLDS:
        raise ValueError(f"unknown world {name!r}; known worlds: {', '.join(WORLDS)}")
    parsed = [p if isinstance(p, Perturbation) else parse_perturbation(p) for p in perturbations]
    names = [p.name for p in parsed]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise ValueError(f"perturbation declared twice: {', '.join(duplicated)}")
    world = WORLDS[name](parsed)
    for p in parsed:
        if p.name == "noise":
            world.sensor_noise = declared_sensor_noise(p)
    return world


__all__ = ["World", "WORLDS", "build_world", "parse_perturbation", "Perturbation"]
