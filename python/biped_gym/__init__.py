"""The biped of Benbrahim & Franklin (1997) as a Gymnasium environment.

``import biped_gym`` registers ``biped/Biped-v1``; ``gymnasium.make("biped/Biped-v1",
scenario="scenarios/symmetric-cpg.json")`` selects a scenario file (default: the embedded
``scenarios/paper.json``). See ``biped_gym.env.BipedEnv`` for the spaces and the reward, and
the module ``biped_gym.env`` for the version history.

``biped/Biped-v0`` is gone: ``gymnasium.make("biped/Biped-v0")`` raises
``gymnasium.error.DeprecatedEnv`` with what changed.
"""

import gymnasium as gym

from biped_gym.env import BipedEnv, OBSERVATION_FIELDS, REWARD_TERMS, V0_GONE

ENV_ID = "biped/Biped-v1"
# The old id stays registered only to refuse it with a message that says what changed
# (unregistered, Gymnasium would only say "deprecated, use v1").
OLD_ENV_ID = "biped/Biped-v0"

if OLD_ENV_ID not in gym.registry:
    gym.register(id=OLD_ENV_ID, entry_point="biped_gym.env:refuse_v0")
if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="biped_gym.env:BipedEnv")

__all__ = ["BipedEnv", "ENV_ID", "OBSERVATION_FIELDS", "OLD_ENV_ID", "REWARD_TERMS", "V0_GONE"]
