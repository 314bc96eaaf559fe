"""Every specification error is raised, with a message naming the level and the factor."""

import jax.numpy as jnp
import numpy as np
import pytest

from aihgm.model import (
    Ascending, Categorical, CategoricalLikelihood, CategoricalPrior, CategoricalTransition, ComponentPolicy,
    Continuous, Descending, Gaussian, GaussianPrior, HierarchicalModel, Level, LinearGaussianLikelihood,
    LinearGaussianTransition, ModelSpecificationError,
)

E = ModelSpecificationError


def cat_level(name="fast", B=None, A=None, period=1, **kw):
    B = np.array([[0.9, 0.2], [0.1, 0.8]]) if B is None else B
    A = np.eye(2) if A is None else A
    return Level(name, states=[Categorical("s", 2)], transitions={"s": CategoricalTransition(B, ["s"])},
                 initial_states={"s": CategoricalPrior([0.5, 0.5])}, sees=[Categorical("o", 2)],
                 likelihoods={"o": CategoricalLikelihood(A, ["s"])}, period=period, **kw)


def gauss_level(name="joint", precision=1.0, obs_precision=4.0, policy=None, likelihood=None, period=1):
    return Level(name, states=[Continuous("q", 2)], actions=[Continuous("tau", 2)],
                 transitions={"q": LinearGaussianTransition("q", np.eye(2), precision)},
                 initial_states={"q": GaussianPrior(np.zeros(2), 1.0)},
                 policies={"tau": policy or ComponentPolicy(lambda b, c: -b["q"], 100.0)},
                 sees=[Continuous("proprioception", 2)],
                 likelihoods={"proprioception": likelihood or LinearGaussianLikelihood({"q": np.eye(2)}, obs_precision)},
                 period=period)


def test_probabilities_must_sum_to_one():
    with pytest.raises(E, match=r"level 'fast', transition of state factor 's'.*sum to one.*0\.9"):
        HierarchicalModel([cat_level(B=np.array([[0.8, 0.2], [0.1, 0.8]]))])
    with pytest.raises(E, match=r"level 'fast', likelihood of modality 'o'.*sum to one"):
        HierarchicalModel([cat_level(A=np.array([[0.5, 0.5], [0.6, 0.5]]))])
    with pytest.raises(E, match=r"level 'fast', transition of state factor 's'.*non-negative"):
        HierarchicalModel([cat_level(B=np.array([[1.2, 0.2], [-0.2, 0.8]]))])


@pytest.mark.parametrize("bad, what", [(-1.0, "positive"), (0.0, "positive"), (np.inf, "finite"), (np.nan, "finite"),
                                       (np.array([[1.0, 2.0], [2.0, 1.0]]), "positive definite"),
                                       (np.array([[1.0, 0.5], [0.0, 1.0]]), "symmetric")])
def test_precisions_must_be_positive_and_finite(bad, what):
    with pytest.raises(E, match=rf"level 'joint', transition of state factor 'q': precision.*{what}"):
        HierarchicalModel([gauss_level(precision=bad)])
    with pytest.raises(E, match=rf"level 'joint', likelihood of modality 'proprioception': precision.*{what}"):
        HierarchicalModel([gauss_level(obs_precision=bad)])


def test_shape_mismatches():
    with pytest.raises(E, match=r"level 'fast', likelihood of modality 'o': table has shape \(3, 2\); expected \(2, 2\)"):
        HierarchicalModel([cat_level(A=np.full((3, 2), 1 / 3))])
    with pytest.raises(E, match=r"level 'joint', likelihood of modality 'proprioception': weight for 'q' has shape \(2, 3\)"):
        HierarchicalModel([gauss_level(likelihood=LinearGaussianLikelihood({"q": np.ones((2, 3))}, 1.0))])
    with pytest.raises(E, match=r"level 'joint', transition of state factor 'q': precision has shape \(3,\)"):
        HierarchicalModel([gauss_level(precision=np.ones(3))])
    with pytest.raises(E, match=r"level 'joint', policy of action factor 'tau': produces values of shape \(3,\)"):
        HierarchicalModel([gauss_level(policy=ComponentPolicy(lambda b, c: jnp.zeros(3), 1.0))])


@pytest.mark.parametrize("period", [0, -20, 2.5, 20.0, "20", True])
def test_periods_must_be_positive_integers(period):
    with pytest.raises(E, match=r"level 'slow': period must be a positive integer"):
        cat_level("slow", period=period)


def test_fastest_level_period_must_be_one():
    with pytest.raises(E, match=r"level 'fast': the fastest level has no level below, so its period must be 1"):
        HierarchicalModel([cat_level("fast", period=20), cat_level("slow", period=50)])


def test_likelihood_for_undeclared_modality():
    with pytest.raises(E, match=r"level 'fast', modality 'imu': likelihoods names a modality the level does not declare"):
        Level("fast", states=[Categorical("s", 2)], transitions={"s": CategoricalTransition(np.eye(2), ["s"])},
              initial_states={"s": CategoricalPrior([0.5, 0.5])},
              likelihoods={"imu": CategoricalLikelihood(np.eye(2), ["s"])})


def test_likelihood_using_undeclared_factor():
    with pytest.raises(E, match=r"level 'joint', likelihood of modality 'proprioception': depends on 'pelvis'"):
        HierarchicalModel([gauss_level(likelihood=LinearGaussianLikelihood({"pelvis": np.eye(2)}, 1.0))])
    # a nonlinear likelihood that reaches for a variable outside its scope
    g = Gaussian(lambda s: s["q"] + s["imu"], 1.0)
    with pytest.raises(E, match=r"level 'joint', likelihood of modality 'proprioception': uses 'imu'"):
        HierarchicalModel([gauss_level(likelihood=g)])


def test_policy_using_undeclared_factor_or_modality():
    with pytest.raises(E, match=r"level 'joint', policy of action factor 'tau': depends on 'velocity'"):
        HierarchicalModel([gauss_level(policy=ComponentPolicy(lambda b, c: -b["velocity"], 1.0, belief=("velocity",)))])
    # a policy prior sees states and context, not raw observations (information factorisation)
    with pytest.raises(E, match=r"level 'joint', policy of action factor 'tau': uses 'proprioception'"):
        HierarchicalModel([gauss_level(policy=Gaussian(lambda e: -e["proprioception"], 1.0))])
    with pytest.raises(E, match=r"level 'joint', action factor 'torque': policies names an action factor the level does not declare"):
        Level("joint", states=[Continuous("q", 1)], transitions={"q": LinearGaussianTransition("q", [[1.0]], 1.0)},
              initial_states={"q": GaussianPrior([0.0], 1.0)}, policies={"torque": lambda e: None})


def test_seen_modality_must_be_generated():
    with pytest.raises(E, match=r"level 'slow', modality 'summary': seen but never generated"):
        HierarchicalModel([cat_level("fast"), Level("slow", states=[Categorical("c", 2)],
                           transitions={"c": CategoricalTransition(np.eye(2), ["c"])},
                           initial_states={"c": CategoricalPrior([0.5, 0.5])}, sees=[Categorical("summary", 2)],
                           period=10)])


def three():
    return [gauss_level("joint"), gauss_level("stability", period=20), gauss_level("planning", period=50)]


def test_links_between_non_adjacent_or_unknown_levels():
    with pytest.raises(E, match=r"link 'planning->joint': a descending link must join adjacent levels"):
        HierarchicalModel(three(), [Descending("planning", "joint")])
    with pytest.raises(E, match=r"link 'joint->stability': a descending link must join adjacent levels"):
        HierarchicalModel(three(), [Descending("joint", "stability")])
    with pytest.raises(E, match=r"link 'joint->planning': an ascending link must join adjacent levels"):
        HierarchicalModel(three(), [Ascending("joint", "planning", "proprioception", LinearGaussianLikelihood({"q": np.eye(2)}, 1.0))])
    with pytest.raises(E, match=r"link 'cerebellum->joint': unknown level 'cerebellum'"):
        HierarchicalModel(three(), [Descending("cerebellum", "joint")])


def test_context_name_collisions_and_link_modality():
    # identity descending context brings 'tau' from stability into joint, which already has an action 'tau'
    with pytest.raises(E, match=r"level 'joint', factor 'tau': its name collides with context from link 'stability->joint'"):
        HierarchicalModel(three(), [Descending("stability", "joint")])
    with pytest.raises(E, match=r"link 'joint->stability': level 'stability' does not declare modality 'imu'"):
        HierarchicalModel(three(), [Ascending("joint", "stability", "imu", LinearGaussianLikelihood({"q": np.eye(2)}, 1.0))])


def test_preferences_must_be_finite_log_preferences_over_categorical_outcomes():
    ok = cat_level(preferences={"o": np.array([0.0, 2.0])})
    assert np.array_equal(ok.C["o"], [0.0, 2.0])
    cat_level(preferences={"o": np.zeros((3, 2))})  # time-indexed (T, n)
    with pytest.raises(E, match=r"level 'fast', preferences of modality 'o': C has shape \(5,\); expected \(2,\) or \(T, 2\)"):
        cat_level(preferences={"o": np.array([0.0, 1.0, np.nan, 2.0, 3.0])})
    with pytest.raises(E, match=r"level 'fast', preferences of modality 'o': C has shape \(2, 2, 2\)"):
        cat_level(preferences={"o": np.zeros((2, 2, 2))})
    with pytest.raises(E, match=r"level 'fast', preferences of modality 'o': log preferences must be finite"):
        cat_level(preferences={"o": np.array([0.0, np.nan])})
    with pytest.raises(E, match=r"level 'fast', preferences of modality 'o': log preferences must be finite"):
        cat_level(preferences={"o": np.array([[0.0, 1.0], [-np.inf, 0.0]])})
    with pytest.raises(E, match=r"level 'joint', preferences of modality 'proprioception'.*categorical modalities only"):
        Level("joint", states=[Continuous("q", 2)], transitions={"q": LinearGaussianTransition("q", np.eye(2), 1.0)},
              initial_states={"q": GaussianPrior(np.zeros(2), 1.0)}, sees=[Continuous("proprioception", 2)],
              likelihoods={"proprioception": LinearGaussianLikelihood({"q": np.eye(2)}, 1.0)},
              preferences={"proprioception": np.zeros(2)})
    # replacing the named part C goes through the same check
    model = HierarchicalModel([ok])
    assert np.array_equal(model.replace("fast/C/o", np.array([1.0, 0.0])).get("fast/C/o"), [1.0, 0.0])
    with pytest.raises(E, match=r"level 'fast', preferences of modality 'o': log preferences must be finite"):
        model.replace("fast/C/o", np.array([np.inf, 0.0]))


@pytest.mark.parametrize("link", [lambda **kw: Descending("slow", "fast", **kw),
                                  lambda **kw: Ascending("fast", "slow", "o", CategoricalLikelihood(np.eye(2), ["s"]), **kw)])
def test_message_gain_and_noise_must_be_finite_and_non_negative(link):
    assert link(gain=0.0, noise=0.5).gain == 0.0  # a cut message with noise is allowed
    with pytest.raises(E, match=r"link '(slow->fast|fast->slow)': noise \(the standard deviation of the noise\) must be "
                                r"finite and >= 0, got -2\.0"):
        link(gain=1.0, noise=-2.0)
    with pytest.raises(E, match=r"link '.*': gain \(the message's gain\) must be finite and >= 0, got -1\.0"):
        link(gain=-1.0)
    with pytest.raises(E, match=r"gain .* got nan"):
        link(gain=np.nan)
    with pytest.raises(E, match=r"noise .* got inf"):
        link(noise=np.inf)
    with pytest.raises(E, match=r"gain must be a scalar"):
        link(gain=np.ones(2))


def test_replacing_a_message_gain_with_a_negative_value_is_rejected():
    fast = cat_level("fast")
    slow = Level("slow", states=[Categorical("c", 2)], actions=[Categorical("g", 2)],
                 transitions={"c": CategoricalTransition(np.eye(2), ["c"])}, initial_states={"c": CategoricalPrior([0.5, 0.5])},
                 policies={"g": CategoricalTransition(np.eye(2), ["c"])}, period=2)
    model = HierarchicalModel([fast, slow], [Descending("slow", "fast")])
    assert model.replace("slow->fast/gain", 0.5).get("slow->fast/gain") == 0.5
    with pytest.raises(E, match=r"link 'slow->fast': gain .* got -0\.5"):
        model.replace("slow->fast/gain", -0.5)
    with pytest.raises(E, match=r"link 'slow->fast': noise .* got -1\.0"):
        model.replace("slow->fast/noise", -1.0)
