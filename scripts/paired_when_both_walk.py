#!/usr/bin/env python3
"""A secondary look at a `biped ablate` table: the cost of transport of two variants, paired by
seed, over only the seeds where both variants' final controllers were confirmed (`learned`).

`biped ablate`'s own comparison (comparison.md) pairs every seed with a cost of transport,
including a controller that falls at once, whose cost of transport (energy over a few
centimetres) can be twenty times a walk's. This script says what the difference is among
walks that walk. It is descriptive, not the declared test.

    python3 scripts/paired_when_both_walk.py results/archive/ablation-reinforcement-tr/ablation.json paper no_reinforcement

Prints, per variant, the runs confirmed and those under 5 % obstacle hits; both variants' median cost of transport over every run, the seeds used, both medians
over them, and the relative difference of the means
(a - b) / b with a 95 % percentile bootstrap interval (10 000 resamples of the seeds, seeded).
"""

import json
import random
import statistics
import sys


def main() -> int:
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    path, a_name, b_name = sys.argv[1:]
    rows = json.load(open(path))
    by = {}
    for r in rows:
        by.setdefault(r["variant"], {})[r["seed"]] = r
    for name in (a_name, b_name):
        if name not in by:
            print(f"{path}: no variant `{name}` (it has {', '.join(sorted(by))})", file=sys.stderr)
            return 2
    a, b = by[a_name], by[b_name]
    seeds = sorted(s for s in a if s in b and a[s]["learned"] and b[s]["learned"])
    if not seeds:
        print("no seed where both variants were confirmed", file=sys.stderr)
        return 1
    cot = lambda v, ss: [v[s]["cost_of_transport"] for s in ss]
    rel = lambda ss: statistics.mean(cot(a, ss)) / statistics.mean(cot(b, ss)) - 1.0
    rng = random.Random(1)
    resampled = sorted(rel([rng.choice(seeds) for _ in seeds]) for _ in range(10_000))
    every = lambda v: [r["cost_of_transport"] for r in v.values() if r["cost_of_transport"] is not None]
    print(f"median cost of transport, every run with one: {a_name} {statistics.median(every(a)):.2f} "
          f"(n = {len(every(a))}), {b_name} {statistics.median(every(b)):.2f} (n = {len(every(b))})")
    for name, v in ((a_name, a), (b_name, b)):
        confirmed = [r for r in v.values() if r["learned"]]
        clean = sum(r["obstacle_hits_per_step"] < 0.05 for r in confirmed)
        print(f"{name}: {len(confirmed)} of {len(v)} confirmed; {clean} of them under 5 % obstacle hits per step")
    print(f"seeds where both were confirmed: {len(seeds)} ({', '.join(map(str, seeds))})")
    print(f"median cost of transport: {a_name} {statistics.median(cot(a, seeds)):.2f}, "
          f"{b_name} {statistics.median(cot(b, seeds)):.2f}")
    print(f"relative difference of the means ({a_name} - {b_name}) / {b_name}: "
          f"{100 * rel(seeds):+.1f} % [{100 * resampled[250]:+.1f}, {100 * resampled[9750]:+.1f}]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
