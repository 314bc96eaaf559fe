"""``aihgm train planner --task box-door [--seed N] [--resume] [--episodes N] [--out DIR] [--install] [--json]``.

Trains the seed paper's Double DQN planner for a task's planning level in its abstract task
(:func:`aihgm.planners.dqn.train`), writes the checkpoint, learning curve and log to DIR (default
runs/train/planner-TASK-seedN) and, with ``--install``, copies the final weights and their log next to the
robot's model (models/planner/), where :class:`aihgm.planners.dqn.DQNPolicy` loads them.
"""

from __future__ import annotations

import argparse
import shlex
import shutil
from pathlib import Path

TASKS = ("box-door",)  # tasks with a planner to train


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The command's options, and ``func=main``, on ``parser``."""
    parser.add_argument("--task", required=True, help=f"the task whose planner to train: {', '.join(TASKS)}")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--episodes", type=int, default=None, help="episodes in all (default the planner's own)")
    parser.add_argument("--resume", action="store_true", help="continue the checkpoint in --out")
    parser.add_argument("--out", default=None, help="output folder (default runs/train/planner-TASK-seedN)")
    parser.add_argument("--install", action="store_true",
                        help="copy the final weights and log to models/planner/ (what DQNPolicy loads)")
    parser.add_argument("--json", action="store_true")
    parser.set_defaults(func=main)


def _command(args: argparse.Namespace, out: Path) -> str:
    words = ["aihgm", "train", "planner", "--task", args.task, "--seed", str(args.seed), "--out", str(out)]
    words += ["--episodes", str(args.episodes)] if args.episodes is not None else []
    words += ["--resume"] * args.resume + ["--install"] * args.install
    return shlex.join(words)


def main(args: argparse.Namespace) -> int:
    if args.task not in TASKS:
        raise ValueError(f"train planner: unknown task {args.task!r}; known: {', '.join(TASKS)}")
    if args.seed < 0:
        raise ValueError(f"--seed must be a non-negative integer, got {args.seed}")
    from aihgm.cli import _print
    from aihgm.planners import dqn

    out = Path(args.out or f"runs/train/planner-{args.task}-seed{args.seed}")
    kwargs = {} if args.episodes is None else {"episodes": args.episodes}
    summary = dqn.train(out, seed=args.seed, resume=args.resume, command=_command(args, out), **kwargs)
    if args.install:
        dqn.DEFAULT_WEIGHTS.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(out / "weights.npz", dqn.DEFAULT_WEIGHTS)
        shutil.copyfile(out / "train.log", dqn.DEFAULT_WEIGHTS.with_name(dqn.DEFAULT_WEIGHTS.stem + "_train.log"))
        summary["installed"] = str(dqn.DEFAULT_WEIGHTS)
    _print(summary, args.json)
    return 0
