"""biped/Biped-v1 is the environment; biped/Biped-v0 is refused with what changed."""

import warnings

import gymnasium as gym
import pytest

import biped_gym


def test_v1_is_the_registered_environment():
    assert biped_gym.ENV_ID == "biped/Biped-v1"
    env = gym.make("biped/Biped-v1")
    assert env.spec.id == "biped/Biped-v1"
    env.close()


def test_v0_is_refused_naming_what_changed():
    with warnings.catch_warnings():
        # Gymnasium warns first that v0 is out of date; the error is what matters here.
        warnings.simplefilter("ignore")
        with pytest.raises(gym.error.DeprecatedEnv) as refused:
            gym.make("biped/Biped-v0")
    message = str(refused.value)
    assert "biped/Biped-v0 is gone" in message
    assert "biped/Biped-v1" in message
    # What changed: the reward's progress term and the robot.
    for change in ("progress", "[-1, 1]", "8 kg", "ESCON 70/10", "5.77 A", "physics step"):
        assert change in message, f"the refusal does not say {change!r}: {message}"


def test_the_version_history_lists_both_versions():
    doc = biped_gym.env.__doc__
    assert "Version history" in doc
    assert "- v1 (" in doc and "- v0 (" in doc
