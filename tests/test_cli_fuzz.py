"""The command line under random and malformed arguments (hypothesis): every case ends in exit 0, 1 or 2, without a
traceback, within a time limit. ``AIHGM_FUZZ_EXAMPLES`` sets how many cases (default 30; the examples are
derandomised, so a run is reproducible)."""

import os
import subprocess
import sys

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

EXAMPLES = int(os.environ.get("AIHGM_FUZZ_EXAMPLES", "30"))
CASE_TIMEOUT_S = 180.0

junk = st.one_of(st.text(max_size=12), st.sampled_from(["", "-", "--", "nan", "inf", "-inf", "1e400", "0x10", "∞", "=", ",", "1,,2"]))
number = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=32).map(repr),
                   st.integers(-10**12, 10**12).map(str), junk)
coordinates = st.one_of(st.lists(number, min_size=0, max_size=4).map(",".join),
                        st.lists(st.floats(-1.0, 1.0), min_size=2, max_size=3).map(lambda v: ",".join(f"{x:.3f}" for x in v)))
perturbation = st.one_of(
    st.sampled_from(["obstacles", "push", "push=100", "push=100,from=left,at=0.05", "push=1e9", "push=-5", "push=100,from=up",
                     "push=100,at=-1", "push=100,frm=back", "incline", "incline=5", "incline=80", "glass", "glass=0", "glass=-1",
                     "amputate=right", "amputate=middle", "amputate", "noise=0", "noise=-1", "noise=0.002,velocity=nan",
                     "load=3", "load=1e9", "load=-2", "wind=3", "push==", "=", ""]),
    st.builds(lambda name, value: f"{name}={value}", st.sampled_from(["push", "incline", "glass", "noise", "load", "amputate"]), number))
lesion = st.one_of(
    st.sampled_from(["scale:joint/precision/encoders=0.5", "scale:joint/precision/encoders=0", "scale:joint/precision/encoders=-1",
                     "cut:joint->stability", "delay:stability->joint=0.004", "delay:stability->joint=-1", "delay:stability->joint=1e9",
                     "noise:joint/precision/encoders=0.1", "replace:stability/legs=none", "scale:nowhere=2", "cut", "scale:", ":",
                     "scale:joint/precision/encoders=nan", "frobnicate:joint->stability"]),
    junk)
PLAUSIBLE = {"obstacles", "push=100", "push=100,from=left,at=0.05", "push=1e9", "incline=5", "incline=80", "glass", "glass=0",
             "amputate=right", "noise=0", "load=3", "load=1e9"}  # (valid, some absurd: they reach the physics)
duration = st.one_of(*[st.floats(0.02, 0.3).map(lambda d: f"{d:.3f}")] * 4, st.sampled_from(["0", "-1", "nan", "inf", "1e9", "abc", ""]))


def _option(task):
    common = [st.tuples(st.just("--seed"), st.one_of(st.integers(0, 2**31).map(str), number)),
              st.tuples(st.just("--perturb"), perturbation), st.tuples(st.just("--lesion"), lesion),
              st.tuples(st.just("--json")), st.tuples(st.sampled_from(["--target", "--right", "--left", "--heading"]), coordinates),
              st.tuples(st.sampled_from(["--gait", "--frame", "--planner"]), st.one_of(st.sampled_from(["fast", "steady", "world", "direct"]), junk)),
              st.tuples(st.just("--unmodelled-load"))]
    plausible = [st.tuples(st.just("--perturb"), perturbation.filter(lambda p: p in PLAUSIBLE))] * 3
    return st.one_of(*common, *plausible, st.tuples(junk)).map(list)


@st.composite
def argv(draw):
    kind = draw(st.sampled_from(["run", "run", "run", "model", "bench", "junk"]))
    if kind == "model":
        return ["model", draw(st.sampled_from(["show", "paths", "draw"])),
                draw(st.one_of(st.sampled_from(["valkyrie", "valkyrie-hierarchy"]), junk)), *draw(st.lists(st.sampled_from(["--json", "--diagram"]), max_size=2))]
    if kind == "bench":  # (the benchmarks themselves take minutes: only their argument handling is fuzzed)
        return ["bench", draw(junk.filter(lambda s: s not in ("inference", "mpc", "stand", "walk")))]
    if kind == "junk":
        return draw(st.lists(junk, max_size=4))
    task = draw(st.sampled_from(["stand", "reach", "walk"])) if draw(st.integers(0, 9)) else draw(junk)
    args = ["run", task] + sum(draw(st.lists(_option(task), max_size=3)), [])
    return args + ["--duration", draw(duration)]  # (runs stay short: at most 0.3 simulated seconds)


@settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(args=argv())
def test_every_argument_list_ends_in_a_meaningful_exit_code_without_a_traceback(args, tmp_path):
    out = subprocess.run([sys.executable, "-m", "aihgm.cli", *args], capture_output=True, text=True, cwd=tmp_path,
                         timeout=CASE_TIMEOUT_S, env={**os.environ, "MUJOCO_GL": "egl"})
    event(f"exit {out.returncode}")  # (pytest --hypothesis-show-statistics: how the cases ended)
    assert out.returncode in (0, 1, 2), (args, out.returncode, out.stderr[-2000:])
    assert "Traceback" not in out.stderr, (args, out.stderr[-2000:])
    if out.returncode == 2:
        assert "error" in out.stderr.lower(), (args, out.stderr[-2000:])  # bad input is named
