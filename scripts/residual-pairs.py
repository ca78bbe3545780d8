#!/usr/bin/env python3
"""The energy-budget residual of block and global steps on the same seeds.

Reads a CSV of `larson run --json` summaries (docs/sweep/n1500-residuals.csv:
time_steps, eta, seed, max_energy_budget_residual, ...) and prints, per
(time steps, eta): the runs, how many exceed the tolerance, the median and the
largest residual; then, for each eta with both kinds, the paired Wilcoxon
signed-rank test of block against global over their common seeds, its exact
two-sided p-value by enumerating every sign assignment.

    python3 scripts/residual-pairs.py docs/sweep/n1500-residuals.csv [--tolerance 1e-3]
"""
import csv
import itertools
import statistics
import sys


def wilcoxon_exact(diffs):
    """W+ of the nonzero differences and its exact two-sided p-value."""
    d = [x for x in diffs if x != 0.0]
    order = sorted(range(len(d)), key=lambda i: abs(d[i]))
    ranks = [0.0] * len(d)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and abs(d[order[j + 1]]) == abs(d[order[i]]):
            j += 1
        for k in range(i, j + 1):
            ranks[order[k]] = (i + j) / 2 + 1
        i = j + 1
    w_plus = sum(r for r, x in zip(ranks, d) if x > 0)
    total = sum(ranks)
    centre = total / 2
    extreme = 0
    count = 0
    for signs in itertools.product((0, 1), repeat=len(d)):
        w = sum(r for r, s in zip(ranks, signs) if s)
        count += 1
        if abs(w - centre) >= abs(w_plus - centre) - 1e-9:
            extreme += 1
    return w_plus, len(d), extreme / count


def main(argv):
    if len(argv) < 2:
        sys.exit(__doc__)
    tolerance = 1e-3
    if "--tolerance" in argv:
        tolerance = float(argv[argv.index("--tolerance") + 1])
    runs = {}
    with open(argv[1]) as f:
        for row in csv.DictReader(f):
            key = (row["time_steps"], float(row["eta"]))
            runs.setdefault(key, {})[int(row["seed"])] = float(row["max_energy_budget_residual"])
    print(f"{'steps':7} {'eta':>6} {'runs':>4} {'above':>5} {'median':>9} {'largest':>9}")
    for (steps, eta), by_seed in sorted(runs.items()):
        r = list(by_seed.values())
        above = sum(x > tolerance for x in r)
        print(f"{steps:7} {eta:6.3f} {len(r):4} {above:5} {statistics.median(r):9.2e} {max(r):9.2e}")
    for eta in sorted({e for _, e in runs}):
        b, g = runs.get(("block", eta)), runs.get(("global", eta))
        if not b or not g:
            continue
        seeds = sorted(set(b) & set(g))
        if len(seeds) < 2:
            continue
        w, n, p = wilcoxon_exact([b[s] - g[s] for s in seeds])
        lower = sum(b[s] < g[s] for s in seeds)
        print(
            f"eta {eta}: block below global on {lower} of {len(seeds)} seeds; "
            f"Wilcoxon W+ = {w:g} of {n} pairs, exact two-sided p = {p:.2g}"
        )


if __name__ == "__main__":
    main(sys.argv)
