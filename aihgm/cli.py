"""The ``aihgm`` command line.

Every ``--json`` output is exactly one JSON object on stdout; logs and progress bars go to stderr. Exit codes: 0 the
run succeeded; 1 the task failed or the robot fell (the summary is written); 2 bad input (nothing is written);
130 interrupted.

    aihgm model show valkyrie|valkyrie-hierarchy [--json] [--diagram FILE]
    aihgm model paths valkyrie-hierarchy [--json]
    aihgm run TASK [--seed N] [--duration S] [--perturb NAME[=VALUE]]... [--lesion KIND:PATH[=VALUE]]...
                   [--out DIR] [--video FILE] [--json] [task options: aihgm run TASK --help]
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
        for key, value in obj.items():  # (values as JSON writes them: true, null, [1.0, 2.0])
            text = value if isinstance(value, str) else json.dumps(value)
            if isinstance(value, (list, dict)) and len(text) > 100:
                text = f"<{type(value).__name__} of {len(value)}>"
            _RESULT.write(f"{key:>22}: {text}\n")
        _RESULT.flush()


HIERARCHY = "valkyrie-hierarchy"


def _hierarchy():
    from aihgm.robot.model import valkyrie_hierarchy

    return valkyrie_hierarchy()


def _model_show(args: argparse.Namespace) -> int:
    if args.name == HIERARCHY:
        from aihgm.robot.describe import describe_hierarchy

        model = _hierarchy()
        if args.diagram:
            from pathlib import Path

            from aihgm.model import draw

            path = Path(args.diagram)
            if path.suffix in (".dot", ".mmd", ".md"):
                path.write_text(model.to_dot() if path.suffix == ".dot" else model.to_mermaid())
            else:
                import matplotlib

                matplotlib.use("Agg")
                import matplotlib.pyplot as plt

                ax = draw(model)
                (ax.figure if hasattr(ax, "figure") else plt.gcf()).savefig(path, dpi=110, bbox_inches="tight")
                plt.close("all")
        _print(describe_hierarchy(model), args.json)
        return 0
    if args.diagram:
        raise ValueError(f"--diagram: only {HIERARCHY} is a hierarchical model with a diagram")
    from aihgm.body import describe

    _print(describe(args.name), args.json)
    return 0


def _model_paths(args: argparse.Namespace) -> int:
    if args.name != HIERARCHY:
        raise ValueError(f"model paths: unknown model {args.name!r}; known: {HIERARCHY}")
    from aihgm.robot.lesions import lesionable_paths

    paths = lesionable_paths(_hierarchy())
    if args.json:
        _RESULT.write(json.dumps({"model": HIERARCHY, "paths": paths}) + "\n")
    else:
        for p in paths:
            _RESULT.write(f"{p['path']:<36} {p['kind']:<10} {'/'.join(p['lesions']):<28} {json.dumps(p['default'])}\n")
    _RESULT.flush()
    return 0


def _run(args: argparse.Namespace) -> int:
    from aihgm.tasks import run_task

    summary = run_task(args.task, seed=args.seed, duration=args.duration, perturbations=args.perturb,
                       out_dir=args.out, video=args.video, extra=vars(args), lesions=args.lesion)
    _print(summary, args.json)
    return 0 if summary["success"] else 1


def _bench_names() -> list[str]:
    import aihgm.bench

    return sorted(m.name.replace("_", "-") for m in pkgutil.iter_modules(aihgm.bench.__path__))


def _bench(args: argparse.Namespace) -> int:
    module = importlib.import_module(f"aihgm.bench.{args.name.replace('-', '_')}")  # (a known name: the parser's choices)
    _print(module.run(quick=args.quick), args.json)
    return 0


def build_parser() -> argparse.ArgumentParser:
    from aihgm import __version__

    parser = argparse.ArgumentParser(prog="aihgm", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"aihgm {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    model = sub.add_parser("model", help="inspect a robot or its hierarchical model").add_subparsers(dest="action", required=True)
    show = model.add_parser("show", help="a robot's masses, joints, limits and sensors, or the robot's hierarchical model")
    show.add_argument("name", help=f"valkyrie (the body) or {HIERARCHY} (its three-level generative model)")
    show.add_argument("--diagram", default=None, metavar="FILE",
                      help=f"{HIERARCHY}: write its diagram (.png/.svg/.pdf drawn, .dot Graphviz, .mmd Mermaid)")
    show.add_argument("--json", action="store_true")
    show.set_defaults(func=_model_show)
    paths = model.add_parser("paths", help="every lesionable part of the robot's model, with its kind and default")
    paths.add_argument("name", help=HIERARCHY)
    paths.add_argument("--json", action="store_true")
    paths.set_defaults(func=_model_paths)

    from aihgm.tasks import TASKS, task_module

    run = sub.add_parser("run", help=f"run a task in simulation and write DIR/summary.json (tasks: {', '.join(TASKS)})")
    tasks = run.add_subparsers(dest="task", required=True, metavar="TASK")
    for name in TASKS:
        module = task_module(name)
        task = tasks.add_parser(name, help=(module.__doc__ or "").strip().splitlines()[0],
                                description=module.__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
        task.add_argument("--seed", type=_seed, default=0)
        task.add_argument("--duration", type=float, default=None, help="simulated seconds (task default if omitted)")
        task.add_argument("--perturb", action="append", default=[], metavar="NAME[=VALUE]",
                          help="declared perturbation, repeatable: obstacles, push=J, incline=DEG, glass=MU, "
                               "amputate=right|left, noise=SIGMA, load=KG")
        task.add_argument("--lesion", action="append", default=[], metavar="KIND:PATH[=VALUE]",
                          help="lesion of the robot's model, repeatable: KIND scale, cut, noise, replace or delay; "
                               f"PATH from `aihgm model paths {HIERARCHY}` (e.g. scale:joint/precision/encoders=0.01)")
        task.add_argument("--out", default=None, help="output folder (default a new runs/TASK-seedN-YYYYmmdd-HHMMSS)")
        task.add_argument("--video", default=None, help="write an MP4 of the run (offscreen, MUJOCO_GL=egl)")
        task.add_argument("--json", action="store_true")
        module.add_arguments(task)
        task.set_defaults(func=_run)

    bench = sub.add_parser("bench", help=f"benchmarks against a baseline measured in the same run ({', '.join(_bench_names())})")
    bench.add_argument("name", choices=_bench_names(), metavar="NAME", help=f"one of: {', '.join(_bench_names())}")
    bench.add_argument("--quick", action="store_true", help="fewer repetitions")
    bench.add_argument("--json", action="store_true")
    bench.set_defaults(func=_bench)
    train = sub.add_parser("train", help="train a learned part of the model").add_subparsers(dest="what", required=True)
    importlib.import_module("aihgm.planners.train_cli").add_arguments(train.add_parser("planner", help="the planning level's Double DQN"))
    return parser


def _stdout_to_stderr():
    """Send file descriptor 1 to stderr, so that banners printed by C libraries (qpOASES, Ipopt) cannot break the
    one-JSON-object-on-stdout contract; return a writer for the real stdout."""
    sys.stdout.flush()
    real = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    return real


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--seed must be a non-negative integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"--seed must be a non-negative integer, got {text!r}")
    return value


COORDINATE_OPTIONS = ("--target", "--right", "--left")


def _join_coordinates(argv: list[str]) -> list[str]:
    """``--target -1.5,2`` as ``--target=-1.5,2``: argparse would read a value starting with '-' as an option."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] in COORDINATE_OPTIONS and i + 1 < len(argv) and argv[i + 1].startswith("-"):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    global _RESULT
    argv = _join_coordinates(sys.argv[1:] if argv is None else list(argv))
    if any(a == "--video" or a.startswith("--video=") for a in argv):
        os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen rendering: before MuJoCo is first imported
    args = build_parser().parse_args(argv)
    _RESULT = _stdout_to_stderr()
    try:
        return args.func(args)
    except (ValueError, KeyError) as error:
        sys.stderr.write(f"aihgm: error: {error}\n")
        return 2
    except OSError as error:  # an output folder or file that cannot be written
        sys.stderr.write(f"aihgm: error: cannot write {error.filename!r}: {error.strerror or error}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("aihgm: interrupted\n")
        return 130
    finally:
        _RESULT.flush()


if __name__ == "__main__":
    sys.exit(main())
