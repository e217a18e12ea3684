"""``biped/Biped-v1``: the simulated biped, one 10 ms control period per step.

The physics, the sensors, the host's target filter, the failure rule, the episode (80 s, the
step-length ramps, the gait clock) and the critics are the Rust code of ``biped`` itself
(``crates/py/src/env.rs`` calls them); this module only shapes them for Gymnasium.

Observation (float32, 32 values; names, units and bounds in ``OBSERVATION_FIELDS``), all from
the encoder counts through ``biped_robot::Sensors`` -- never from ground truth:

====  ==========================================  =========  ==================
idx   what                                        unit       bounds
====  ==========================================  =========  ==================
0-5   joint angles from the encoders (right hip,  rad        [-pi, pi]
      knee, ankle, left hip, knee, ankle)
6-11  their rates (difference of encoder angles   rad/s      [-100, 100]
      over the control period)
12    posture (torso from vertical, + leaning     rad        [-pi/2, pi/2]
      back), from the arm encoders
13    posture rate                                rad/s      [-100, 100]
14    body (hip) height above the ground          m          [0, 2]
15    its rate                                    m/s        [-10, 10]
16    support foot from the encoders: +1 right,               [-1, 1]
      -1 left (the lower foot)
17    double support (both feet within 1 cm)      0 or 1     [0, 1]
18-21 right foot x, y; left foot x, y (x from     m          x [-2, 2], y [-1, 2]
      the hip, y above the ground)
22    step-length command (ramped 0 -> S -> 0)    m          [-1, 1]
23    walking-period command T                    s          [0, 10]
24-25 gait phase as sin, cos of 2 pi phase                   [-1, 1]
26-31 the joint targets the host last sent        rad        [-pi, pi]
====  ==========================================  =========  ==================

Values outside the bounds are clipped into them (only a falling robot's last readings get
there).

Action (float32, 6 values in [-1, 1], values beyond are clipped): *absolute* joint targets
about the standing pose, ``target_i = centre_i + a_i * reach_i``, with the centre the
simulator's standing pose (all joints 0) and the reach the distance to the farther joint limit
(``action_centre_and_reach()``). The target then goes through the real host's filter
(``biped_hw::TargetFilter`` with ``SerialOptions::default().max_target_change_rad``, 0.1 rad
per control period in the default options): clamped into the joint limits and to that change
from the last target, in whole encoder counts. So ``a = 0`` holds the standing pose, and no
action can move a target faster than the real robot's host would.

Reward: ``alive * w_alive + progress * w_progress + paper * w_paper`` with
``reward_weights`` (default ``alive=1, progress=1, paper=1``), each raw term in
``info["reward_terms"]``:

- ``alive``: 1 per period survived, 0 at the failure (ours, as Walker2d's healthy reward:
  every paper critic is <= 0, so without it falling at once would be the best return);
- ``progress``: the encoder odometry of the period (how far the support foot moved back
  under the hip, as ``learn --sim`` counts a walk's distance) divided by what the scenario's
  full commanded speed 2 S / T covers in one period, clipped to [-1, 1] (1 = walking at the
  commanded speed or faster; unclipped, a falling body's feet swinging back under the hip
  counted as metres of progress, and PPO learned to dive for them);
- ``paper`` = the total critic of Figure 10 on the raw reinforcements, ``sum c_i r_i /
  sum c_i`` with the scenario's ``critic`` weights c (posture, height, energy, step) of the
  enabled guardians (``critic_shares()``): ``posture`` 0 within the scenario's threshold
  falling linearly to -(1 - gamma) at the clip, ``height`` the same outside the band around
  the running average height, ``energy`` -(J drawn in the period) / energy_scale_j, ``step``
  -1 when the free foot enters one of the step guardian's obstacles; ``failure`` is -1 at a
  failure, counted, as in the paper, by the posture and height critics.

``terminated``: the failure rule of ``learn --sim`` (``Sensors::failure``: |posture| beyond
the scenario's limit, pi/5, or body height below its minimum, 0.6 m; or a diverged
simulation), ``info["failure"]`` names it. ``truncated``: the scenario's target walk
(``learning.target_walk_s``, 80 s) reached. At the end of an episode
``info["episode_summary"]`` has the summary, ``walked`` and ``target_walk`` judged as ``learn`` judges
them (80 s without failure and at least half the commanded distance by encoder odometry).

``reset(seed=s)``: episode n after it starts from ``episode_seed(s, n)``, the start of episode
n of ``biped learn --sim --seed s``; the same seed and actions give the same bytes.

Version history:

- v1 (2026-12-22): the id changed because the reward and the robot had changed under v0.
  Nothing else differs from v0's last state. The robot is the one ``results/README.md`` calls
  "the robot of 2026-12-21": RE 40 motors behind ESCON 70/10 amplifiers set to 5.77 A
  continuous and 15 A peak, each motor's winding solved inside the physics step and its
  electrics integrated at 0.25 ms, rapier at 3 substeps of 5 Gauss-Seidel passes. The reward
  is ``alive + progress + paper``, with ``progress`` clipped to [-1, 1].
- v0 (2026-12-16, gone): first registered with ``progress`` unclipped and weighted 2. Then,
  under the same id, ``progress`` was clipped to [-1, 1] at weight 1 (a PPO policy had learned
  to dive for unclipped progress); the torso went from 10 to 8 kg and the hip and knee PID
  gains from 200 and 360 to 100 and 150 V/rad; the amplifiers went from ESCON 50/5 (5 A
  continuous) to ESCON 70/10 at 5.77 A (2026-12-16); and the motors' windings moved inside
  the physics step (2026-12-21), which changed every trajectory and the energy term. Results
  made under v0 are therefore not all of one environment. ``gymnasium.make("biped/Biped-v0")``
  raises ``gymnasium.error.DeprecatedEnv`` saying so.
"""

from __future__ import annotations

import math
import os
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import error, spaces

from biped_gym import _biped

OBSERVATION_FIELDS: list[tuple[str, str, float, float]] = list(_biped.Env.observation_fields())
REWARD_TERMS: list[str] = list(_biped.Env.reward_terms())
JOINTS = ("right hip", "right knee", "right ankle", "left hip", "left knee", "left ankle")
WEIGHTS = ("alive", "progress", "paper")

V0_GONE = (
    "biped/Biped-v0 is gone: use biped/Biped-v1. Under the v0 id the reward and the robot "
    "changed: the progress term was clipped to [-1, 1] at weight 1 (it was unclipped at "
    "weight 2), the torso went from 10 to 8 kg with softer hip and knee PID gains, the "
    "amplifiers became ESCON 70/10s at 5.77 A continuous (ESCON 50/5s at 5 A before), and "
    "the motors' windings moved inside the physics step (2026-12-21), which changed every "
    "walk and the energy term. v1 is the environment as it is now; the version history is "
    "in the docstring of biped_gym.env."
)


def refuse_v0(**kwargs: Any) -> gym.Env:
    """The entry point of ``biped/Biped-v0``: it only raises, naming what changed in v1."""
    raise error.DeprecatedEnv(V0_GONE)


class BipedEnv(gym.Env):
    """The biped of ``biped`` (rapier2d), Gymnasium style. See the module's documentation."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        scenario: str | os.PathLike[str] | None = None,
        reward_weights: dict[str, float] | None = None,
        render_mode: str | None = None,
    ) -> None:
        super().__init__()
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: this environment does not render")
        weights: dict[str, float] = {}
        for name, value in (reward_weights or {}).items():
            if name not in WEIGHTS:
                raise ValueError(
                    f"unknown reward weight {name!r}: the weights are {', '.join(WEIGHTS)}"
                )
            try:
                v = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"reward weight {name} = {value!r} is not a number") from None
            if not math.isfinite(v):
                raise ValueError(f"reward weight {name} = {v} is not finite")
            weights[name] = v
        if scenario is not None:
            scenario = os.fspath(scenario)
            if not isinstance(scenario, str):
                raise ValueError(f"scenario {scenario!r} must be a file path")
        self.scenario_path = scenario
        self._env = _biped.Env(scenario, **weights)
        low = np.array([f[2] for f in OBSERVATION_FIELDS], dtype=np.float32)
        high = np.array([f[3] for f in OBSERVATION_FIELDS], dtype=np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(len(JOINTS),), dtype=np.float32)
        self.observation_names = [f[0] for f in OBSERVATION_FIELDS]
        self.reward_weights = dict(zip(WEIGHTS, self._env.weights()))
        self.critic_shares = dict(zip(("posture", "height", "energy", "step"), self._env.critic_shares()))
        self.control_period_s = self._env.control_period_s()
        self.duration_s = self._env.duration_s()
        self.max_target_change_rad = self._env.max_target_change_rad()
        self.scenario_name = self._env.scenario_name()
        self._time_s = 0.0

    def action_centre_and_reach(self) -> tuple[np.ndarray, np.ndarray]:
        centre, reach = self._env.action_centre_and_reach()
        return np.asarray(centre), np.asarray(reach)

    def scenario_json(self) -> str:
        return self._env.scenario_json()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
                raise ValueError(f"seed {seed!r} must be an integer")
            if not 0 <= int(seed) < 2**64:
                raise ValueError(f"seed {seed} must be in [0, 2**64)")
            seed = int(seed)
        if options:
            raise ValueError(f"unknown reset option(s) {sorted(options)}: this environment takes none")
        super().reset(seed=seed)
        obs = self._env.reset(seed)
        self._time_s = 0.0
        return np.asarray(obs, dtype=np.float32), {"episode_seed": self._env.episode_seed()}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise ValueError(f"action {action!r} is not 6 numbers: {e}") from None
        if a.shape != (len(JOINTS),):
            raise ValueError(
                f"action has shape {a.shape}, expected ({len(JOINTS)},): "
                f"one value per joint ({', '.join(JOINTS)})"
            )
        if not np.isfinite(a).all():
            i = int(np.flatnonzero(~np.isfinite(a))[0])
            raise ValueError(f"action[{i}] ({JOINTS[i]}) is {a[i]}: every action must be finite")
        obs, reward, terminated, truncated, terms, failure, hit, filt = self._env.step(a.tolist())
        self._time_s += self.control_period_s
        info: dict[str, Any] = {
            "reward_terms": dict(zip(REWARD_TERMS, terms)),
            "failure": failure,
            "obstacle_hit": hit,
            "filter": {"nonfinite": filt[0], "clamped": filt[1], "rate_limited": filt[2]},
        }
        if terminated or truncated:
            info["episode_summary"] = self.summary()
        return np.asarray(obs, dtype=np.float32), reward, terminated, truncated, info

    def summary(self) -> dict[str, Any]:
        """The episode so far, judged as ``biped learn`` judges a walk."""
        s = self._env.summary()
        keys = (
            "walk_s",
            "failure",
            "control_periods",
            "odometry_m",
            "desired_distance_m",
            "energy_j",
            "obstacle_hits",
            "walked",
            "target_walk",
        )
        return dict(zip(keys, s))
