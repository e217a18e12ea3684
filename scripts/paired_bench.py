#!/usr/bin/env python3
"""Two `biped bench` tables paired by seed: the robustness pass fraction over every seed, and
the cost of transport over the seeds where both final controllers were confirmed, as the mean
difference (B - A) with a 95 % percentile bootstrap interval (10 000 resamples of the seeds,
seeded, so the same tables print the same interval).

    python3 scripts/paired_bench.py A/bench.json B/bench.json

Used where two scenarios, not two variants of one, are compared (`biped ablate` pairs the
variants of one scenario itself, in its comparison.md).
"""

import json
import random
import statistics
import sys


def bootstrap(d):
    rng = random.Random(1)
    means = sorted(statistics.mean(rng.choice(d) for _ in d) for _ in range(10000))
    return statistics.mean(d), means[250], means[9749]


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    tables = []
    for path in sys.argv[1:]:
        try:
            tables.append({r["seed"]: r for r in json.load(open(path))})
        except (OSError, ValueError, KeyError, TypeError) as e:
            print(f"{path}: not a bench table ({e})", file=sys.stderr)
            return 2
    a, b = tables
    seeds = sorted(set(a) & set(b))
    if not seeds:
        print("the two tables share no seed", file=sys.stderr)
        return 1
    print(f"seeds: {len(seeds)} ({seeds[0]}-{seeds[-1]})")
    print(f"learned: {sum(a[s]['learned'] for s in seeds)} and {sum(b[s]['learned'] for s in seeds)}")
    for key, only_learned in (("robustness_pass_fraction", False), ("cost_of_transport", True)):
        both = [
            s
            for s in seeds
            if a[s][key] is not None
            and b[s][key] is not None
            and (not only_learned or (a[s]["learned"] and b[s]["learned"]))
        ]
        if not both:
            print(f"{key}: no seed to pair")
            continue
        mean, lo, hi = bootstrap([b[s][key] - a[s][key] for s in both])
        ma = statistics.mean(a[s][key] for s in both)
        mb = statistics.mean(b[s][key] for s in both)
        print(f"{key}, {len(both)} seeds: {ma:.3f} -> {mb:.3f}, difference {mean:+.3f} [{lo:+.3f}, {hi:+.3f}]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
