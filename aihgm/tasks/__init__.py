"""Runnable tasks: configurations of the one runner (:mod:`aihgm.robot.runner`): ``aihgm run TASK``.

Each task module defines its :class:`~aihgm.robot.runner.Task`, ``add_arguments(parser)`` (its own command-line
options) and ``from_options(options) -> Task``.
"""

from __future__ import annotations

import importlib

TASKS = {"stand": "aihgm.tasks.stand", "reach": "aihgm.tasks.reach", "walk": "aihgm.tasks.walk",
         "box-door": "aihgm.tasks.box_door"}


def task_module(name: str):
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; known tasks: {', '.join(TASKS)}")
    return importlib.import_module(TASKS[name])


def run_task(name: str, seed: int = 0, duration: float | None = None, perturbations=(), out_dir=None, video=None,
             extra: dict | None = None, lesions=()) -> dict:
    """Run task ``name`` with its options ``extra`` and ``lesions`` (``KIND:PATH[=VALUE]`` texts or
    :class:`~aihgm.lesions.Lesion` s); returns the summary."""
    from aihgm.robot.lesions import check, parse
    from aihgm.robot.model import valkyrie_hierarchy
    from aihgm.robot.runner import run

    task = task_module(name).from_options(dict(extra or {}))
    lesions = [parse(text, seed) if isinstance(text, str) else text for text in lesions]
    check(valkyrie_hierarchy(command=task.command, planning=task.planning_level()), lesions)  # before anything is written
    return run(task, seed=seed, duration=duration, perturbations=perturbations, lesions=lesions, out_dir=out_dir,
               video=video)
