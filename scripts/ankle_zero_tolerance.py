#!/usr/bin/env python3
"""How much ankle calibration error a controller tolerates: walks each checkpoint frozen
(`biped eval`, 3 walks of 80 s) with both ankle encoders reading zero R rad away from the
joint's zero (`--ankle-encoder-zero-rad R`), for each R, and writes one CSV row per
checkpoint and R: the walks' lengths and whether all three walked the 80 s.

The window of R a controller walks in says how far from its learned joint angles the gait
can be pushed before it falls; slopes, backlash, an uneven floor and a heavier cart all push
the ankles off by comparable angles (results/archive/README.md, "Why no seed walks the slopes ...", 2026-12-21).

    python3 scripts/ankle_zero_tolerance.py target/release/biped out.csv CHECKPOINT...
    python3 scripts/ankle_zero_tolerance.py --summary out.csv...

Each eval writes into a temporary directory that is removed afterwards. `--summary` reads
such CSVs and prints, per zero error, how many controllers walked all three walks and the
median of their shortest walks.
"""

import csv
import json
import statistics
import subprocess
import sys
import tempfile

ZERO_ERRORS_RAD = [-0.03, -0.02, -0.01, -0.005, 0.0, 0.005, 0.01, 0.02, 0.03]
WALKS = 3
TARGET_S = 80.0


def walks_s(biped: str, checkpoint: str, zero_rad: float) -> list:
    """The frozen walks of `checkpoint` with both ankle encoders off by `zero_rad`."""
    with tempfile.TemporaryDirectory() as out:
        run = subprocess.run(
            [biped, "--quiet", "eval", "--checkpoint", checkpoint,
             "--ankle-encoder-zero-rad", str(zero_rad), "--episodes", str(WALKS),
             "--no-pictures", "--out", out, "--force"],
            capture_output=True, text=True)
        # `biped eval` exits 1 when a walk fell; anything else is an error.
        if run.returncode not in (0, 1):
            raise RuntimeError(f"biped eval failed ({run.returncode}): {run.stderr.strip()}")
        with open(f"{out}/summary.json") as f:
            return json.load(f)["walks_s"]


def summary(paths: list) -> None:
    """Per zero error: the controllers that walked every walk, and the median shortest walk."""
    for path in paths:
        with open(path) as f:
            rows = list(csv.DictReader(f))
        controllers = len({r["checkpoint"] for r in rows})
        print(f"{path}: {controllers} controllers")
        for z in sorted({float(r["ankle_encoder_zero_rad"]) for r in rows}):
            at = [r for r in rows if float(r["ankle_encoder_zero_rad"]) == z]
            walked = sum(int(r["passed"]) for r in at)
            shortest = statistics.median(
                min(float(r[f"walk{i + 1}_s"]) for i in range(WALKS)) for r in at)
            print(f"  {z:+.3f} rad: {walked} of {len(at)} walk every walk; "
                  f"median shortest walk {shortest:.1f} s")


def main() -> int:
    if len(sys.argv) >= 3 and sys.argv[1] == "--summary":
        summary(sys.argv[2:])
        return 0
    if len(sys.argv) < 4:
        print(__doc__, file=sys.stderr)
        return 2
    biped, out_csv, checkpoints = sys.argv[1], sys.argv[2], sys.argv[3:]
    with open(out_csv, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["checkpoint", "ankle_encoder_zero_rad", "passed"]
                   + [f"walk{i + 1}_s" for i in range(WALKS)])
        for c in checkpoints:
            for r in ZERO_ERRORS_RAD:
                walks = walks_s(biped, c, r)
                passed = all(x >= TARGET_S for x in walks)
                w.writerow([c, r, int(passed)] + [f"{x:.2f}" for x in walks])
                f.flush()
                print(c, r, "walks" if passed else "falls", walks, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
