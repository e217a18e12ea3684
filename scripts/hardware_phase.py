#!/usr/bin/env python3
"""The hardware phase (section 4.3) of several seeds on the emulated robot, as a user runs it
by hand, one command after another, and one table of what each run reached.

    python3 scripts/hardware_phase.py BIPED SCENARIO OUT SEEDS [MAX_HOURS]

For each seed N of SEEDS (e.g. 100-109 or 1,3,5):

1. `BIPED --quiet learn --sim --scenario SCENARIO --seed N --out OUT/sim-seedN`;
2. `BIPED emulate --seed N` (today's `scenarios/hardware.json` robot, embedded), and against
   it `BIPED --quiet learn --hw PORT --from OUT/sim-seedN/checkpoint.json --auto-reset
   --no-pacing --max-hours MAX_HOURS --out OUT/hw-seedN` (default 1 hour of walking);
3. a fresh `BIPED emulate --seed N+1000` (another seed: other noise, other restarts), and
   against it `BIPED --quiet eval --hw PORT --checkpoint OUT/hw-seedN/checkpoint.json
   --auto-reset --no-pacing --episodes 3 --out OUT/eval-seedN`: the hardware-learned
   controller, frozen.

Writes OUT/hardware-phase.csv and OUT/hardware-phase.md (a row a seed) from the commands'
summary.json files, and prints the table. Everything is a command of `biped`; this script
only runs them in order and reads what they wrote.
"""

import csv
import json
import subprocess
import sys
from pathlib import Path


def seeds_of(text):
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out.extend(range(int(a), int(b) + 1))
        else:
            out.append(int(part))
    return out


def run(cmd):
    """Runs a command; its exit code (1 means it ran but did not learn or fell)."""
    return subprocess.run(cmd, stdout=subprocess.DEVNULL).returncode


def against_emulator(biped, emulator_seed, host_cmd):
    """Starts `biped emulate --seed S`, runs host_cmd with its port in place of PORT, and
    stops the emulator; the host command's exit code."""
    emulator = subprocess.Popen(
        [biped, "emulate", "--seed", str(emulator_seed)],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        port = emulator.stdout.readline().strip()
        if not port:
            raise SystemExit(f"biped emulate --seed {emulator_seed} printed no port")
        return run([port if a == "PORT" else a for a in host_cmd])
    finally:
        emulator.terminate()
        emulator.wait()


def main():
    if len(sys.argv) not in (5, 6):
        print(__doc__, file=sys.stderr)
        return 2
    biped, scenario, out, seeds = sys.argv[1:5]
    max_hours = sys.argv[5] if len(sys.argv) == 6 else "1"
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for n in seeds_of(seeds):
        sim, hw, ev = out / f"sim-seed{n}", out / f"hw-seed{n}", out / f"eval-seed{n}"
        run([biped, "--quiet", "learn", "--sim", "--scenario", scenario, "--seed", str(n),
             "--out", str(sim)])
        against_emulator(biped, n, [
            biped, "--quiet", "learn", "--hw", "PORT", "--from", str(sim / "checkpoint.json"),
            "--auto-reset", "--no-pacing", "--max-hours", max_hours, "--out", str(hw)])
        against_emulator(biped, n + 1000, [
            biped, "--quiet", "eval", "--hw", "PORT", "--checkpoint",
            str(hw / "checkpoint.json"), "--auto-reset", "--no-pacing", "--episodes", "3",
            "--out", str(ev)])
        s = json.loads((sim / "summary.json").read_text())
        h = json.loads((hw / "summary.json").read_text())
        e = json.loads((ev / "summary.json").read_text())
        curve = list(csv.DictReader((hw / "fig14.csv").open()))
        # The first row of the learning curve that holds an 80 s walk: walking hours then.
        target = float(json.loads((sim / "scenario.json").read_text())["learning"]["target_walk_s"])
        first_80 = next((float(r["walking_time_h"]) for r in curve
                         if float(r["longest_walk_s"]) >= target), None)
        walks = e["walks_s"]
        rows.append({
            "seed": n,
            "sim_learned": s["learned"],
            "hw_first_average_walk_s": h["first_episodes_average_walk_s"],
            "hw_walking_h_to_first_80s_walk": first_80,
            "hw_confirmed": h["learned"],
            "hw_walking_h": h["walking_hours"],
            "hw_dead_h": h["dead_hours"],
            "hw_episodes": h["episodes"],
            "hw_final_average_walk_s": h["average_walk_s"],
            "frozen_walks_s": " ".join(f"{w:.1f}" for w in walks),
            "frozen_3x80": len(walks) == 3 and all(w >= target for w in walks),
            "hw_wall_s": h["wall_seconds"],
        })
        print(rows[-1], flush=True)
    with (out / "hardware-phase.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    fmt = lambda v: "" if v is None else (f"{v:.3f}" if isinstance(v, float) else str(v))
    lines = ["| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(rows[0])]
    lines += ["| " + " | ".join(fmt(v) for v in r.values()) + " |" for r in rows]
    reached = sum(1 for r in rows if r["hw_walking_h_to_first_80s_walk"] is not None)
    frozen = sum(1 for r in rows if r["frozen_3x80"])
    lines.append("")
    lines.append(f"{reached} of {len(rows)} reached an 80 s walk within {max_hours} h of "
                 f"walking; {frozen} of {len(rows)} hardware-learned controllers walked 3 x 80 s "
                 "frozen on a fresh emulator.")
    (out / "hardware-phase.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
