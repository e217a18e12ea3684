#!/usr/bin/env python3
"""What each part of the architecture contributes: `biped ablate` tables from several starting
points, one markdown table. For each start and variant: runs learned, the median simulated
hours to learn (over the runs that learned; the longest in brackets), and, paired by seed
with the first variant of the table (`paper`), the mean difference (variant - paper) of the
simulated hours to learn (over seeds where both learned), of the robustness pass fraction
(every seed) and of the cost of transport (seeds where both learned), each with a 95 %
percentile bootstrap interval (10 000 resamples of the seeds, seeded: scripts/paired_bench.py's
own `bootstrap`, so the same tables print the same table).

    python3 scripts/contribution_table.py LABEL=DIR/ablation.json [LABEL=DIR/ablation.json ...]
"""

import json
import statistics
import sys

from paired_bench import bootstrap  # the same seeded resampling, so both print alike


def paired(base, runs, field, both_learned):
    d = []
    for seed, r in runs.items():
        b = base.get(seed)
        if b is None or r[field] is None or b[field] is None:
            continue
        if both_learned and not (r["learned"] and b["learned"]):
            continue
        d.append(r[field] - b[field])
    if len(d) < 2:
        return "-"
    m, lo, hi = bootstrap(d)
    return f"{m:+.3f} [{lo:+.3f}, {hi:+.3f}] (n = {len(d)})"


def median_hours(runs):
    h = sorted(r["sim_hours_to_learn"] for r in runs.values() if r["learned"])
    if not h:
        return "-"
    return f"{statistics.median(h):.3f} ({h[-1]:.3f})"


def mean_of(runs, field):
    v = [r[field] for r in runs.values() if r[field] is not None]
    return f"{statistics.mean(v):.3f}" if v else "-"


def main() -> int:
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    print("| start | variant | learned | median sim h to learn (longest) | sim h, paired | "
          "robustness | robustness, paired | cost of transport | cost of transport, paired |")
    print("|---|---|---|---|---|---|---|---|---|")
    for arg in sys.argv[1:]:
        label, _, path = arg.partition("=")
        try:
            rows = json.load(open(path))
        except (OSError, ValueError) as e:
            print(f"{path}: not an ablation table ({e})", file=sys.stderr)
            return 2
        variants = []
        by = {}
        for r in rows:
            if r["variant"] not in by:
                variants.append(r["variant"])
                by[r["variant"]] = {}
            by[r["variant"]][r["seed"]] = r
        base = by[variants[0]]
        for v in variants:
            runs = by[v]
            first = v == variants[0]
            learned = sum(r["learned"] for r in runs.values())
            cost = [r["cost_of_transport"] for r in runs.values()
                    if r["learned"] and r["cost_of_transport"] is not None]
            print("| " + " | ".join([
                label,
                f"`{v}`",
                f"{learned} of {len(runs)}",
                median_hours(runs),
                "" if first else paired(base, runs, "sim_hours_to_learn", True),
                mean_of(runs, "robustness_pass_fraction"),
                "" if first else paired(base, runs, "robustness_pass_fraction", False),
                f"{statistics.mean(cost):.2f}" if cost else "-",
                "" if first else paired(base, runs, "cost_of_transport", True),
            ]) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
