"""The seed paper's Double DQN planner: its abstract task, its update, its checkpoints, the shipped weights."""

import argparse

import jax
import numpy as np
import pytest

from aihgm.planners import abstract_task as at
from aihgm.planners import dqn, train_cli
from aihgm.robot import box_door_plan as plan

TINY = dict(n_envs=3, buffer=1000, batch=16, learn_start=16, eps_episodes=3, checkpoint_every=3, select_episodes=8)


def _state(place, box, door, arms):
    return np.array([[plan.PLACES.index(place), plan.BOX.index(box), plan.DOOR.index(door),
                      plan.ARM_MODES.index(arms)]])


def _rollout(seed, n=200, steps=10):
    rng = np.random.default_rng(seed)
    s, states, obs = at.spawn(rng, n), [], []
    for _ in range(steps):
        s = at.step(rng, s, rng.integers(0, at.N_ACTIONS, n))
        states.append(s)
        obs.append(at.encode(at.observe(rng, s)))
    return np.stack(states), np.stack(obs)


def test_abstract_task_is_reproducible_and_its_states_valid():
    states, obs = _rollout(3)
    again, obs_again = _rollout(3)
    assert np.array_equal(states, again) and np.array_equal(obs, obs_again)
    assert not np.array_equal(states, _rollout(4)[0])
    assert (states >= 0).all() and (states < np.array(at.SIZES)).all()
    assert obs.shape[-1] == at.N_OBS and np.allclose(obs.sum(-1), len(plan.MODALITIES))  # one hot per modality
    s = at.spawn(np.random.default_rng(0), 20_000)
    assert abs(np.mean(s[:, 0] == plan.PLACES.index("elsewhere")) - at.SPAWNS["start"]) < 0.02
    at_door = s[:, 0] == plan.PLACES.index("door")
    assert abs(at_door.mean() - at.SPAWNS["door"]) < 0.02
    assert abs(np.mean(s[at_door, 1] == plan.BOX.index("on_table2")) - 0.5) < 0.03
    assert (s[~at_door, 1] == plan.BOX.index("on_table1")).all() and (s[:, 2:] == 0).all()  # closed, nominal


def test_steps_follow_the_levels_transitions():
    rng = np.random.default_rng(0)
    u = np.full(4000, plan.SUBGOALS.index("table1+box"))
    nxt = at.step(rng, np.repeat(_state("table1", "on_table1", "closed", "nominal"), 4000, 0), u)
    assert (nxt[:, 3] == plan.ARM_MODES.index("box")).all() and (nxt[:, 0] == plan.PLACES.index("table1")).all()
    assert abs(np.mean(nxt[:, 1] == plan.BOX.index("in_hands")) - plan.GRASP) < 0.03


def test_reward_is_table_s2():
    cases = {("goal", "on_table2", "open", "nominal"): 0.1 + 2 + 2 + 5, ("table1", "in_hands", "closed", "box"): 1.0,
             ("elsewhere", "on_table1", "closed", "nominal"): 0.1, ("door", "dropped", "open", "button"): 2.0,
             ("table2", "on_table2", "closed", "box"): 2.0}
    for state, r in cases.items():
        assert at.reward(_state(*state))[0] == pytest.approx(r), state
    assert at.delivered(_state("goal", "on_table2", "open", "box"))[0]
    assert not at.delivered(_state("goal", "in_hands", "open", "box"))[0]


def test_a_double_dqn_update_reduces_the_td_loss_on_a_fixed_batch():
    rng = np.random.default_rng(0)
    n = 128
    one_hot = lambda: rng.integers(0, 2, (n, at.N_OBS)).astype(np.float32)  # noqa: E731
    batch = {"obs": one_hot(), "action": rng.integers(0, 12, n), "reward": rng.random(n).astype(np.float32),
             "next_obs": one_hot(), "done": np.zeros(n, np.float32)}
    params = dqn.init_params(jax.random.PRNGKey(0), (at.N_OBS, 64, 64, at.N_ACTIONS))
    optimizer, update = dqn.make_update(1e-3, 0.99, 0.005, 1.0)
    stacked = {k: np.stack([v] * 20) for k, v in batch.items()}
    new, _, _, losses = update(params, params, optimizer.init(params), stacked)
    before = float(dqn.td_loss(params, params, batch, 0.99, 1.0))
    assert float(losses[0]) == pytest.approx(before, rel=1e-5)
    assert float(dqn.td_loss(new, params, batch, 0.99, 1.0)) < 0.9 * before


def test_resume_continues_exactly_as_an_uninterrupted_run(tmp_path):
    whole = dqn.train(tmp_path / "whole", episodes=6, progress=False, **TINY)
    dqn.train(tmp_path / "split", episodes=3, progress=False, **TINY)
    split = dqn.train(tmp_path / "split", episodes=6, resume=True, progress=False, **TINY)
    assert split["episodes"] == whole["episodes"] == 6 and split["updates"] == whole["updates"] > 0
    assert split["selected_episode"] == whole["selected_episode"]
    weights = [dqn.load_weights(tmp_path / run / "weights.npz") for run in ("whole", "split")]
    for a, b in zip(*weights):
        assert np.array_equal(a["w"], b["w"]) and np.array_equal(a["b"], b["b"])
    curve = (tmp_path / "whole" / "learning_curve.csv").read_text()
    assert curve == (tmp_path / "split" / "learning_curve.csv").read_text() and len(curve.splitlines()) == 7
    assert (tmp_path / "split" / "learning_curve.png").exists()
    with pytest.raises(ValueError, match="other hyper-parameters"):
        dqn.train(tmp_path / "split", episodes=9, resume=True, progress=False, **{**TINY, "lr": 1e-4})
    with pytest.raises(ValueError, match="no checkpoint"):
        dqn.train(tmp_path / "none", episodes=3, resume=True, progress=False, **TINY)


OBS_AT_TABLE1 = dict(near=1, box_on_table=1, box_in_hands=0, door_open=0, arms_nominal=1)
OBS_AT_GOAL = dict(near=4, box_on_table=2, box_in_hands=0, door_open=1, arms_nominal=1)
OBS_PRESSED = dict(near=3, box_on_table=2, box_in_hands=0, door_open=1, arms_nominal=0)


def test_the_shipped_weights_plan_the_task():
    policy = dqn.DQNPolicy()
    assert policy.fingerprint == at.fingerprint(), \
        "the planning level changed since training: aihgm train planner --task box-door --install"
    assert plan.SUBGOALS[policy.act(OBS_AT_TABLE1)] == "table1+box"  # grasp, standing at table 1
    assert plan.SUBGOALS[policy.act(OBS_AT_GOAL)] == "goal+nominal"  # the box on table 2, the door open: stay
    assert plan.decode(policy.act(OBS_PRESSED))[0] == "goal"  # the door just opened: through it
    p = policy.probs(OBS_AT_TABLE1, temperature=2.0)
    assert p.shape == (12,) and p.sum() == pytest.approx(1.0) and int(np.argmax(p)) == policy.act(OBS_AT_TABLE1)
    assert policy.probs(OBS_AT_TABLE1, 0.1).max() > p.max()


def test_bad_input_names_what_is_wrong():
    policy = dqn.DQNPolicy()
    with pytest.raises(ValueError, match="'smell'"):
        policy.q({**OBS_AT_TABLE1, "smell": 0})
    with pytest.raises(ValueError, match="'near'"):
        policy.q({**OBS_AT_TABLE1, "near": 5})
    with pytest.raises(ValueError, match="'door_open'"):
        policy.q({k: v for k, v in OBS_AT_TABLE1.items() if k != "door_open"})
    with pytest.raises(ValueError, match="temperature"):
        policy.probs(OBS_AT_TABLE1, 0.0)
    parser = argparse.ArgumentParser()
    train_cli.add_arguments(parser)
    with pytest.raises(ValueError, match="box-door"):
        train_cli.main(parser.parse_args(["--task", "conveyor"]))
