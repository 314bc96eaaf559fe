"""The ``aihgm`` command line.

Every ``--json`` output is exactly one JSON object on stdout; logs and progress bars go to stderr.

    aihgm model show valkyrie [--json]
    aihgm run TASK [--seed N] [--duration S] [--perturb NAME[=VALUE]]... [--out DIR] [--video FILE] [--json]
    aihgm bench NAME [--quick] [--json]
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import pkgutil
import sys


_RESULT = sys.stdout  # where the result goes; everything else printed meanwhile is sent to stderr (see main)


def _print(obj: dict, as_json: bool) -> None:
    if as_json:
        _RESULT.write(json.dumps(obj) + "\n")
        _RESULT.flush()
    else:
        for key, value in obj.items():
            if isinstance(value, (list, dict)) and len(json.dumps(value)) > 100:
                value = f"<{type(value).__name__} of {len(value)}>"
            _RESULT.write(f"{key:>22}: {value}\n")
        _RESULT.flush()


def _model_show(args: argparse.Namespace) -> int:
    from aihgm.body import describe

    _print(describe(args.name), args.json)
    return 0


def _run(args: argparse.Namespace) -> int:
    from aihgm.tasks import run_task

    summary = run_task(
        args.task,
        seed=args.seed,
        duration=args.duration,
        perturbations=args.perturb,
        out_dir=args.out,
        video=args.video,
        extra=vars(args),
    )
    _print(summary, args.json)
    return 0


def _bench_names() -> list[str]:
    import aihgm.bench

    return sorted(m.name for m in pkgutil.iter_modules(aihgm.bench.__path__))


def _bench(args: argparse.Namespace) -> int:
    names = _bench_names()
    if args.name not in names:
        raise SystemExit(f"aihgm bench: unknown benchmark {args.name!r}; known: {', '.join(names)}")
    module = importlib.import_module(f"aihgm.bench.{args.name}")
    _print(module.run(quick=args.quick), args.json)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="aihgm", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)

    model = sub.add_parser("model", help="inspect a robot model").add_subparsers(dest="action", required=True)
    show = model.add_parser("show", help="masses, joints, limits and sensors of a robot")
    show.add_argument("name", help="robot name, e.g. valkyrie")
    show.add_argument("--json", action="store_true")
    show.set_defaults(func=_model_show)

    run = sub.add_parser("run", help="run a task in simulation and write DIR/summary.json")
    run.add_argument("task", help="task name: stand, ...")
    run.add_argument("--seed", type=int, default=0)
    run.add_argument("--duration", type=float, default=None, help="simulated seconds (task default if omitted)")
    run.add_argument("--perturb", action="append", default=[], metavar="NAME[=VALUE]",
                     help="declared perturbation, repeatable: obstacles, push=J, incline=DEG, glass=MU, amputate=right|left, noise=SIGMA, load=KG")
    run.add_argument("--out", default=None, help="output folder (default runs/TASK-seedN)")
    run.add_argument("--video", default=None, help="write an MP4 of the run (offscreen, MUJOCO_GL=egl)")
    run.add_argument("--json", action="store_true")
    run.add_argument("--right", default=None, help="reach, walk: right-hand target X,Y,Z (pelvis frame)")
    run.add_argument("--left", default=None, help="reach, walk: left-hand target X,Y,Z (pelvis frame)")
    run.add_argument("--frame", default="pelvis", choices=["pelvis", "world"], help="reach: frame of the targets")
    run.add_argument("--planner", default="mpc", choices=["mpc", "direct"],
                     help="reach: minimum-jerk MPC (default) or the target sent straight to IK (baseline)")
    run.add_argument("--target", default=None, help="walk: pelvis target X,Y")
    run.add_argument("--heading", type=float, default=None, help="walk: final heading in radians")
    run.add_argument("--gait", default="fast", choices=["fast", "steady"],
                     help="walk: the fast gait (default: 0.41 m/s on the table's random targets) or the steady one "
                          "(0.30 m/s; catches a push at more phases of the gait)")
    run.add_argument("--unmodelled-load", action="store_true",
                     help="walk: leave the carried load's mass (--perturb load=KG) out of the walker's model, so that "
                          "feedback alone carries it (default: the walker knows the box it holds)")
    run.set_defaults(func=_run)

    bench = sub.add_parser("bench", help="benchmarks against a baseline measured in the same run")
    bench.add_argument("name", help="benchmark name (a module of aihgm.bench)")
    bench.add_argument("--quick", action="store_true", help="fewer repetitions")
    bench.add_argument("--json", action="store_true")
    bench.set_defaults(func=_bench)
    return parser


def _stdout_to_stderr():
    """Send file descriptor 1 to stderr, so that banners printed by C libraries (qpOASES, Ipopt) cannot break the
    one-JSON-object-on-stdout contract; return a writer for the real stdout."""
    sys.stdout.flush()
    real = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    return real


def main(argv: list[str] | None = None) -> int:
    global _RESULT
    args = build_parser().parse_args(argv)
    _RESULT = _stdout_to_stderr()
    try:
        return args.func(args)
    except (ValueError, KeyError) as error:
        sys.stderr.write(f"aihgm: error: {error}\n")
        return 2
    finally:
        _RESULT.flush()


if __name__ == "__main__":
    sys.exit(main())
