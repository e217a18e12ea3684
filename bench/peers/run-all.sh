#!/usr/bin/env bash
# The peers benchmark of results/archive/README.md, one training at a time, niced: PPO seeds 1-3,
# then SAC seed 1, each with a budget of 1 simulated hour on the embedded paper scenario.
# SAC is tested every 2 simulated minutes (PPO every 10), so that a run stopped early still
# has a recent frozen-walk test in its summary.json.
set -uo pipefail
cd "$(dirname "$0")/../.."
PY=${PYTHON:-python}
for s in ${PPO_SEEDS:-1 2 3}; do
  nice -n 19 "$PY" bench/peers/train.py --algo ppo --seed "$s" --sim-hours 1 --out "bench/peers/runs/ppo-seed$s"
done
nice -n 19 "$PY" bench/peers/train.py --algo sac --seed 1 --sim-hours 1 --check-every-sim-min 2 --out bench/peers/runs/sac-seed1
