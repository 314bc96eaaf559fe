r"""The planning level of task 1 (box and door): a categorical model of the task's progress, written down.

**States** (four factors, the robot's belief about the task; Friston et al. 2017's deep temporal models, one tick
every 2 s):

- ``place``: where the robot is among the task's places: elsewhere, table 1, table 2, the door (its button), the goal;
- ``box``: on table 1, in the hands, on table 2, dropped;
- ``door``: closed, open;
- ``arms``: the arms' mode, the last one sent down: nominal, box (both hands to the box), button (the right hand).

**Action** ``goal`` (a sub-goal for the stability level), the seed's discrete action space (PAPER_NOTES: pelvis goals × arm modes): one of four pelvis
goals (table 1, table 2, the door, the goal) with one of three arm modes, 12 in all, index ``3·goal + mode``. It
controls all four factors (:class:`aihgm.messages.level_categorical.CategoricalLevel` plans such an action once
per policy step).

**Transitions** ``B`` (each column a distribution):

- ``place``: a goal is reached with probability ``ARRIVE`` per tick (else the robot is still on its way,
  elsewhere) and kept once there; the goal beyond the door is reached only through an open door (closed: the
  robot stops at the door);
- ``box``: the arms act where the robot stands, its pelvis goal the place it is at (walking on, they keep what they
  hold), and a grasp or a put-down takes a few seconds, so it is done within a tick with a probability: mode box at
  table 1 grasps it (``GRASP``); held, mode box keeps it; held, another mode puts it down: on table 2 (``PLACE``;
  ``DROP``: dropped; else still held) or table 1 where the robot stands at one, dropped anywhere else;
- ``door``: mode button, standing at the door with the hands free, opens it (``PRESS``); open stays open;
- ``arms``: the mode sent.

**Observations** (the seed's Booleans o³ and where the robot is), carried up from the stability level's beliefs
(:mod:`aihgm.tasks.box_door`): ``box_in_hands``, ``box_on_table`` (none, table 1, table 2), ``door_open``,
``arms_nominal``, ``near`` (the place), each seen correctly with probability ``1 − CONFUSION``.

**Preferences** ``C`` (log-probabilities of outcomes): the box on table 2 most, the box in the hands next, then the
door open and the goal. Their order makes a short horizon plan the task's sub-goals in order (a nearer but later
reward, the door, weighs less than the box). ``D``: most likely the box on table 1, the door closed and the arms
nominal, the place unknown (the first observations settle it: a robot may be spawned anywhere, as the seed's
training does).
"""

from __future__ import annotations

import numpy as np

from aihgm.model import (
    Categorical, CategoricalLikelihood, CategoricalPolicy, CategoricalPrior, CategoricalTransition, Level,
)

PLACES = ("elsewhere", "table1", "table2", "door", "goal")
BOX = ("on_table1", "in_hands", "on_table2", "dropped")
DOOR = ("closed", "open")
ARM_MODES = ("nominal", "box", "button")
GOALS = PLACES[1:]  # the pelvis goals of the action space
SUBGOALS = tuple(f"{g}+{m}" for g in GOALS for m in ARM_MODES)
ARRIVE, GRASP, PLACE, DROP, PRESS, CONFUSION = 0.7, 0.5, 0.5, 0.05, 0.5, 0.02
PREFERENCES = {"box_in_hands": (0.0, 3.0), "box_on_table": (0.0, 0.0, 6.0), "door_open": (0.0, 1.0),
               "arms_nominal": (0.0, 0.1), "near": (0.0, 0.0, 0.0, 0.0, 2.0)}
PLANNING = "planning"


def decode(subgoal: int) -> tuple[str, str]:
    """(pelvis goal, arm mode) of a sub-goal index."""
    if not 0 <= int(subgoal) < len(SUBGOALS):
        raise ValueError(f"sub-goal {subgoal} is not one of 0..{len(SUBGOALS) - 1}")
    return GOALS[int(subgoal) // len(ARM_MODES)], ARM_MODES[int(subgoal) % len(ARM_MODES)]


def _place_transition() -> np.ndarray:
    """B[place', place, door, u]."""
    B = np.zeros((len(PLACES), len(PLACES), len(DOOR), len(SUBGOALS)))
    for u in range(len(SUBGOALS)):
        goal, _ = decode(u)
        for d, door in enumerate(DOOR):
            target = PLACES.index("door" if goal == "goal" and door == "closed" else goal)
            for s in range(len(PLACES)):
                if s == target:
                    B[target, s, d, u] = 1.0
                else:
                    B[target, s, d, u], B[PLACES.index("elsewhere"), s, d, u] = ARRIVE, 1.0 - ARRIVE
    return B


def _box_transition() -> np.ndarray:
    """B[box', box, place, u]."""
    B = np.zeros((len(BOX), len(BOX), len(PLACES), len(SUBGOALS)))
    i = {name: k for k, name in enumerate(BOX)}
    for u in range(len(SUBGOALS)):
        goal, mode = decode(u)
        for p, place in enumerate(PLACES):
            for b, box in enumerate(BOX):
                out = np.zeros(len(BOX))
                if goal != place:  # walking on: the arms keep what they hold
                    out[b] = 1.0
                elif box == "on_table1" and mode == "box" and place == "table1":
                    out[i["in_hands"]], out[i["on_table1"]] = GRASP, 1.0 - GRASP
                elif box == "in_hands" and mode != "box":
                    if place == "table2":
                        out[i["on_table2"]], out[i["dropped"]], out[i["in_hands"]] = PLACE, DROP, 1.0 - PLACE - DROP
                    else:
                        out[i["on_table1" if place == "table1" else "dropped"]] = 1.0
                else:
                    out[b] = 1.0
                B[:, b, p, u] = out
    return B


def _door_transition() -> np.ndarray:
    """B[door', door, place, box, u]."""
    B = np.zeros((len(DOOR), len(DOOR), len(PLACES), len(BOX), len(SUBGOALS)))
    for u in range(len(SUBGOALS)):
        goal, mode = decode(u)
        for p, place in enumerate(PLACES):
            for b, box in enumerate(BOX):
                B[1, 1, p, b, u] = 1.0
                press = mode == "button" and place == goal == "door" and box != "in_hands"
                B[:, 0, p, b, u] = (1.0 - PRESS, PRESS) if press else (1.0, 0.0)
    return B


def _arms_transition() -> np.ndarray:
    """B[arms', arms, u]: the mode sent."""
    B = np.zeros((len(ARM_MODES), len(ARM_MODES), len(SUBGOALS)))
    for u in range(len(SUBGOALS)):
        B[ARM_MODES.index(decode(u)[1]), :, u] = 1.0
    return B


def _seen(table: np.ndarray) -> np.ndarray:
    """A likelihood from its noiseless table (outcomes × states): each outcome right with 1 − CONFUSION."""
    n = table.shape[0]
    return (1.0 - CONFUSION) * table + CONFUSION * (1.0 - table) / max(n - 1, 1)


def likelihoods() -> dict[str, tuple[np.ndarray, tuple[str, ...]]]:
    """Modality -> (A, the factors it depends on)."""
    in_hands = np.array([[1, 0, 1, 1], [0, 1, 0, 0]], float)
    on_table = np.array([[0, 1, 0, 1], [1, 0, 0, 0], [0, 0, 1, 0]], float)
    return {"box_in_hands": (_seen(in_hands), ("box",)), "box_on_table": (_seen(on_table), ("box",)),
            "door_open": (_seen(np.eye(2)), ("door",)),
            "arms_nominal": (_seen(np.array([[0, 1, 1], [1, 0, 0]], float)), ("arms",)),
            "near": (_seen(np.eye(len(PLACES))), ("place",))}


MODALITIES = {"box_in_hands": ("no", "yes"), "box_on_table": ("none", "table1", "table2"), "door_open": ("no", "yes"),
              "arms_nominal": ("no", "yes"), "near": PLACES}


def box_door_planning_level(period: int = 50) -> Level:
    """The planning level of task 1 (see the module's docstring), ``period`` stability ticks per tick."""
    A = likelihoods()
    return Level(
        PLANNING,
        states=[Categorical("place", len(PLACES), labels=PLACES), Categorical("box", len(BOX), labels=BOX),
                Categorical("door", len(DOOR), labels=DOOR), Categorical("arms", len(ARM_MODES), labels=ARM_MODES)],
        actions=[Categorical("goal", len(SUBGOALS), labels=SUBGOALS)],
        transitions={"place": CategoricalTransition(_place_transition(), ["place", "door"], control="goal"),
                     "box": CategoricalTransition(_box_transition(), ["box", "place"], control="goal"),
                     "door": CategoricalTransition(_door_transition(), ["door", "place", "box"], control="goal"),
                     "arms": CategoricalTransition(_arms_transition(), ["arms"], control="goal")},
        initial_states={"place": CategoricalPrior(np.full(len(PLACES), 1.0 / len(PLACES))),
                        "box": CategoricalPrior(np.array([0.85, 0.05, 0.05, 0.05])),
                        "door": CategoricalPrior(np.array([0.9, 0.1])), "arms": CategoricalPrior(np.array([0.9, 0.05, 0.05]))},
        sees=[Categorical(m, len(labels), labels=labels) for m, labels in MODALITIES.items()],
        likelihoods={m: CategoricalLikelihood(a, deps) for m, (a, deps) in A.items()},
        policies={"goal": CategoricalPolicy(np.full(len(SUBGOALS), 1.0 / len(SUBGOALS)))},  # habit: uniform
        preferences={m: np.array(c) for m, c in PREFERENCES.items()},
        period=period,
    )
