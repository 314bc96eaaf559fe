"""``flat``: open ground for standing, reaching and walking; perturbations are placed along +x ahead of the robot."""

from __future__ import annotations

from aihgm.worlds.perturbations import Layout, Perturbation, apply_to_spec, robot_spec
from aihgm.worlds.scene import add_floor
from aihgm.worlds.world import World

LAYOUT = Layout(obstacles=((1.2, 0.25), (1.6, -0.2), (2.0, 0.15)), incline_start=(1.0, 0.0), glass_centre=(1.4, 0.0))


def build(perturbations: list[Perturbation]) -> World:
    spec = robot_spec(perturbations)
    spec.modelname = "flat"
    add_floor(spec)
    mechanisms = apply_to_spec(spec, LAYOUT, perturbations)
    return World("flat", spec, start=(0.0, 0.0, 0.0), mechanisms=mechanisms, perturbations=list(perturbations))
