"""biped/Biped-v1: Gymnasium's checker, seeded determinism, the failure rule, bad input."""

import json
import math
import pathlib

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import biped_gym
from biped_gym import BipedEnv

REPO = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "scenarios"


def test_check_env_passes_without_warnings():
    import warnings

    # Made through the registry, as a user makes it: not a single warning.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make(biped_gym.ENV_ID).unwrapped)
    # Made directly, the checker can only regret that there is no spec to test render modes.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(BipedEnv())
    assert all("spec" in str(w.message) for w in caught), [str(w.message) for w in caught]


def rollout(seed: int, steps: int = 1000) -> bytes:
    """A random rollout: the action space's own seeded stream, resets on every end."""
    env = gym.make(biped_gym.ENV_ID)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    chunks = [obs.tobytes()]
    episodes = 1
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        terms = np.array(list(info["reward_terms"].values()), dtype=np.float64)
        chunks += [obs.tobytes(), np.float64(reward).tobytes(), bytes([terminated, truncated]), terms.tobytes()]
        if terminated or truncated:
            obs, _ = env.reset()
            chunks.append(obs.tobytes())
            episodes += 1
    env.close()
    assert episodes > 1, "a random policy falls within 1000 periods"
    return b"".join(chunks)


def test_a_1000_step_random_rollout_is_deterministic_under_a_seed():
    a = rollout(2024)
    assert a == rollout(2024)
    assert a != rollout(2025)


def test_spaces_are_documented_and_hold_the_observations():
    env = BipedEnv()
    assert env.observation_space.shape == (len(biped_gym.OBSERVATION_FIELDS),) == (32,)
    names = [f[0] for f in biped_gym.OBSERVATION_FIELDS]
    assert names[:3] == ["right_hip_rad", "right_knee_rad", "right_ankle_rad"]
    assert "posture_rad" in names and "body_height_m" in names and "phase_sin" in names
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    height = obs[names.index("body_height_m")]
    assert 0.8 < height < 0.9, height
    assert obs[names.index("period_cmd_s")] == pytest.approx(json.loads(env.scenario_json())["gait"]["period_s"])
    assert set(biped_gym.REWARD_TERMS) == {"alive", "progress", "posture", "height", "energy", "step", "failure"}


def test_standing_still_survives_and_is_not_a_walk():
    env = BipedEnv()
    env.reset(seed=1)
    energy = 0.0
    for _ in range(300):
        obs, reward, terminated, truncated, info = env.step(np.zeros(6, dtype=np.float32))
        assert not terminated and not truncated
        assert info["reward_terms"]["alive"] == 1.0
        # A period may draw nothing (braking energy is not returned to the supply), never less.
        assert info["reward_terms"]["energy"] <= 0.0
        energy += info["reward_terms"]["energy"]
    assert energy < 0.0
    s = env.summary()
    assert s["failure"] is None and not s["walked"] and not s["target_walk"]


def test_a_crouch_fails_by_the_failure_rule():
    env = BipedEnv()
    env.reset(seed=1)
    crouch = np.array([0.0, -1.0, 0.0, 0.0, -1.0, 0.0], dtype=np.float32)
    for _ in range(1000):
        obs, reward, terminated, truncated, info = env.step(crouch)
        if terminated:
            break
    assert terminated and not truncated
    assert info["failure"] in ("height", "posture")
    assert info["reward_terms"]["failure"] == -1.0
    assert info["episode_summary"]["failure"] == info["failure"]
    with pytest.raises(RuntimeError, match="reset"):
        env.step(crouch)


def test_the_scenario_file_is_selectable():
    env = BipedEnv(scenario=SCENARIOS / "symmetric-cpg.json")
    assert env.scenario_name == "symmetric-cpg"
    assert gym.make(biped_gym.ENV_ID, scenario=str(SCENARIOS / "symmetric-cpg.json")).unwrapped.scenario_name == "symmetric-cpg"
    assert BipedEnv().scenario_name == "paper"


def test_a_nan_action_is_a_value_error_naming_it():
    env = BipedEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action\[2\] \(right ankle\) is nan"):
        env.step([0.0, 0.0, math.nan, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"action\[0\].*inf"):
        env.step(np.array([np.inf, 0, 0, 0, 0, 0]))
    # The environment is still usable.
    env.step(np.zeros(6))


@pytest.mark.parametrize("bad", [np.zeros(5), np.zeros((2, 6)), [], 0.0])
def test_a_wrong_shape_is_a_value_error_naming_it(bad):
    env = BipedEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(bad)


def test_a_non_numeric_action_is_a_value_error():
    env = BipedEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(["a", "b", "c", "d", "e", "f"])


def test_an_unknown_scenario_field_is_a_value_error_naming_it(tmp_path):
    scenario = json.loads((SCENARIOS / "paper.json").read_text())
    scenario["gait"]["stride_colour"] = "blue"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(scenario))
    with pytest.raises(ValueError, match="stride_colour"):
        BipedEnv(scenario=path)
    with pytest.raises(ValueError, match="no-such-file"):
        BipedEnv(scenario=tmp_path / "no-such-file.json")
    scenario = json.loads((SCENARIOS / "paper.json").read_text())
    scenario["gait"]["period_s"] = -1.0
    path.write_text(json.dumps(scenario))
    with pytest.raises(ValueError, match="period_s"):
        BipedEnv(scenario=path)


def test_bad_weights_seeds_and_order_are_clear_errors():
    with pytest.raises(ValueError, match="unknown reward weight 'speed'"):
        BipedEnv(reward_weights={"speed": 1.0})
    with pytest.raises(ValueError, match="progress"):
        BipedEnv(reward_weights={"progress": float("nan")})
    env = BipedEnv()
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(np.zeros(6))
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=1.5)


def test_actions_go_through_the_hosts_rate_limit():
    env = BipedEnv()
    before, _ = env.reset(seed=0)
    obs, *_, info = env.step(np.ones(6))
    targets = obs[26:32]
    assert info["filter"]["rate_limited"] == 4  # hips and ankles
    assert info["filter"]["clamped"] == 2  # the knees, asked beyond their stop
    assert np.all(np.abs(targets - before[26:32]) <= env.max_target_change_rad + 1e-6)
    assert targets[1] <= 0.0 and targets[4] <= 0.0, "the knees never above their stop"


def test_the_frozen_walk_test_does_not_count_standing_as_walking():
    import sys

    sys.path.insert(0, str(REPO / "bench" / "peers"))
    import confirm

    (walk,) = confirm.frozen_walks(lambda obs: np.zeros(6), 1, seed=5)
    # 80 s without failure, but not half the commanded distance: not the target walk.
    assert walk["walk_s"] == pytest.approx(80.0) and walk["failure"] is None
    assert not walk["walked"] and not walk["target_walk"]
    assert walk["desired_distance_m"] > 10.0
