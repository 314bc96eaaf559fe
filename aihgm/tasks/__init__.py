"""Runnable tasks: ``aihgm run TASK`` builds a world, runs the levels in the simulator and writes a summary."""

from __future__ import annotations

import importlib

TASKS = {"stand": "aihgm.tasks.stand", "reach": "aihgm.tasks.reach", "walk": "aihgm.tasks.walk"}


def run_task(name: str, **kwargs) -> dict:
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; known tasks: {', '.join(TASKS)}")
    return importlib.import_module(TASKS[name]).run(**kwargs)
