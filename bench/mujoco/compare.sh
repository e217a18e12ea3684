#!/usr/bin/env bash
# Our simulator's real-time factor against MuJoCo's Walker2d, on the same machine in the same
# run (the target: at least 2x MuJoCo's tightest loop). Figures in results/BENCHMARKS.md.
#
#   bench/mujoco/compare.sh            # 3 rounds
#   ROUNDS=5 SECONDS_PER_LOOP=5 PYTHON=/path/to/python bench/mujoco/compare.sh
#   SIM_ARGS="--scenario candidate.json" bench/mujoco/compare.sh   # our side on another scenario
#
# Each round runs, back to back, `biped sim --controller stand --duration 300` and `biped sim
# --controller sway --duration 120` (the whole simulator: PID loops, motors, rapier, encoders,
# ground truth, the trajectory's rows; the real-time factor from summary.json, which times the
# simulation loop and not the writing of trajectory.csv after it) and bench/mujoco/walker2d_rtf.py
# (Gymnasium's Walker2d-v5 model stepped by mujoco.mj_step: a Python loop, nstep=4, nstep=1000,
# and the tightest, nstep=50000 calls from a reset). Rounds alternate the two so that a change
# in the machine's load falls on both. Each one's best round is the figure least disturbed by
# other work on the machine, and the ratio of bests is the headline (the stand run against the
# tightest loop); medians are given beside them. PYTHON
# must have mujoco, gymnasium and numpy (default /work/venv/bin/python). Builds the release
# binary first; honours CARGO_TARGET_DIR.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
python="${PYTHON:-/work/venv/bin/python}"
rounds="${ROUNDS:-3}"
seconds="${SECONDS_PER_LOOP:-3}"
read -r -a sim_args <<< "${SIM_ARGS:-}"
target="${CARGO_TARGET_DIR:-$root/target}"
biped="$target/release/biped"

(cd "$root" && cargo build --release --quiet)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
echo "rustc: $(rustc --version); $("$python" --version 2>&1)"
echo "our side: biped sim ${SIM_ARGS:-(the embedded paper scenario)}"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
for r in $(seq 1 "$rounds"); do
    "$biped" --quiet sim "${sim_args[@]}" --controller stand --duration 300 --seed 1 \
        --out "$work/stand-$r" 2>/dev/null
    "$biped" --quiet sim "${sim_args[@]}" --controller sway --duration 120 --seed 1 \
        --out "$work/sway-$r" 2>/dev/null
    "$python" "$here/walker2d_rtf.py" --seconds "$seconds" > "$work/mujoco-$r.json"
    echo "round $r done, load average $(cut -d' ' -f1 /proc/loadavg)"
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"

"$python" - "$work" "$rounds" <<'PY'
import json, statistics, sys
work, rounds = sys.argv[1], int(sys.argv[2])
rs = range(1, rounds + 1)
ours = {}
for c in ["stand", "sway"]:
    runs = [json.load(open(f"{work}/{c}-{r}/summary.json")) for r in rs]
    assert not any(s["fell"] for s in runs), f"the {c} run fell"
    ours[c] = [s["real_time_factor"] for s in runs]
mjs = [json.load(open(f"{work}/mujoco-{r}.json")) for r in rs]
m0 = mjs[0]
names = {
    "python_loop": "one `mj_step` a step from Python",
    "nstep_frame_skip": "`mj_step(nstep=4)` (Gymnasium's frame skip)",
    "nstep_1000": "`mj_step(nstep=1000)`",
    "nstep_50000": "`mj_step(nstep=50000)` (the tightest loop)",
}
theirs = {l: [m["loops"][l]["real_time_factor"] for m in mjs] for l in m0["loops"]}
dt = m0["timestep_s"]
print(f"\nMuJoCo {m0['mujoco']}, Gymnasium {m0['gymnasium']}, numpy {m0['numpy']}, Python {m0['python']}")
print(f"Walker2d-v5: {m0['integrator']}, timestep {dt} s; ours: 2 ms step\n")
print("| simulator | steps/s (best) | real-time factor per round | best | median |")
print("|---|---|---|---|---|")
rows = [(f"biped sim --controller {c} ({'300' if c == 'stand' else '120'} s)", v) for c, v in ours.items()]
rows += [(f"MuJoCo Walker2d, {names.get(l, l)}", v) for l, v in theirs.items()]
for name, v in rows:
    print(f"| {name} | {max(v) / dt:,.0f} | " + ", ".join(f"{x:.1f}" for x in v)
          + f" | {max(v):.1f} | {statistics.median(v):.1f} |")
print("\nOurs over MuJoCo's, best over best (median over median):\n")
print("| ours | " + " | ".join(theirs) + " |")
print("|---|" + "---|" * len(theirs))
for c, v in ours.items():
    print(f"| {c} | " + " | ".join(
        f"**{max(v) / max(t):.2f}** ({statistics.median(v) / statistics.median(t):.2f})"
        for t in theirs.values()) + " |")
PY
