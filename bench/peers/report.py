#!/usr/bin/env python3
"""The peers table of results/archive/README.md: every bench/peers/runs/*/summary.json (train.py)
beside the paper architecture's runs of `biped bench` (its bench.json).

    python bench/peers/report.py --bench "biped bench=bench/peers/runs/biped-bench-paper/bench.json"
"""

from __future__ import annotations

import argparse
import json
import pathlib

HERE = pathlib.Path(__file__).resolve().parent


def fmt(x, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def learned_label(r: dict) -> str:
    """`learned` of a bench row: since issue 10 it means three frozen walks of the target
    (the row then lists them); before, one target walk made while learning."""
    if not r["learned"]:
        return "no"
    if "confirmation_walks_s" in r:
        return "yes (3 frozen 80 s walks)"
    return "yes (one 80 s walk while learning)"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--bench", action="append", default=[], help="LABEL=PATH of a `biped bench` bench.json (repeatable)")
    args = ap.parse_args()
    print("| learner | seed | budget used, sim h | confirmed walk (3 frozen 80 s walks) | sim h to it | wall s to it | longest frozen walk s (that also walked) | longest training walk s | wall s in all |")
    print("|---|---|---|---|---|---|---|---|---|")
    for spec in args.bench:
        label, _, path = spec.rpartition("=")
        for r in json.loads(pathlib.Path(path).read_text()):
            print(
                f"| paper architecture, {r['variant']} ({label or path}) | {r['seed']} | {r['sim_hours']:.3f} | "
                f"{learned_label(r)} | {fmt(r['sim_hours_to_learn'], '.3f')} | "
                f"{fmt(r['wall_seconds'] if r['learned'] else None, '.1f')} | - | {r['longest_walk_s']:.1f} | {r['wall_seconds']:.1f} |"
            )
    for path in sorted(pathlib.Path(args.runs).glob("*/summary.json")):
        s = json.loads(path.read_text())
        if "algo" not in s:
            continue  # a `biped bench` directory
        used = f"{s['trained_sim_h']:.3f}" + ("" if s.get("finished", True) else " (unfinished)")
        print(
            f"| {s['algo'].upper()} (SB3 {s['versions']['stable_baselines3']}) | {s['seed']} | {used} | "
            f"{'yes' if s['confirmed'] else 'no'} | {fmt(s['sim_h_to_confirmed_walk'], '.3f')} | {fmt(s['wall_s_to_confirmed_walk'], '.0f')} | "
            f"{s['longest_frozen_walk_s']:.2f} ({s.get('longest_frozen_walking_s', 0.0):.2f}) | {s['longest_training_walk_s']:.2f} | {s['wall_s_total']:.0f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
