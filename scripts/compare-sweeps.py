#!/usr/bin/env python3
"""Two sweeps of the same cells, cell by cell: the object count (by the
default rule, objects of at least max(2, 0.1 M_J) particles, re-counted from
each row's object_particles) and the largest share, A against B.

Per cell: the mean of each, and a two-sided permutation test of the
difference of the means (20 000 relabellings of the seeds, seeded). Across
cells: an exact two-sided sign test of the cells' differences (ties left
out). With --paired, the runs of both files on the same (alpha, beta, seed)
as pairs too: over every pair, the mean difference B - A of each statistic,
a sign test, and a two-sided sign-flip permutation test of the mean (20 000
random flips, seeded). Standard library only.

    python3 scripts/compare-sweeps.py A.csv B.csv [--min-particles 2] [--jeans-fraction 0.1] [--paired]
"""
import argparse
import csv
import math
import random
from collections import defaultdict


def count(row, min_particles, jeans_fraction):
    n, alpha = int(row["n"]), float(row["alpha"])
    floor = max(min_particles, math.ceil(jeans_fraction * n * (2 * alpha) ** 1.5 - 1e-9))
    parts = [int(p) for p in row["object_particles"].split(";") if p]
    return sum(1 for p in parts if p >= floor)


def runs(path, args):
    out = {}
    for row in csv.DictReader(open(path)):
        key = (float(row["alpha"]), float(row["beta"]), int(row["seed"]))
        out[key] = (count(row, args.min_particles, args.jeans_fraction), float(row["largest_share"]))
    return out


def sign_flip_p(diffs, rng, rounds=20000):
    observed = abs(sum(diffs))
    hits = 0
    for _ in range(rounds):
        if abs(sum(d if rng.random() < 0.5 else -d for d in diffs)) >= observed - 1e-12:
            hits += 1
    return (hits + 1) / (rounds + 1)


def paired(args, rng):
    A, B = runs(args.a, args), runs(args.b, args)
    common = sorted(set(A) & set(B))
    print(f"paired by (alpha, beta, seed): {len(common)} pairs")
    for name, i in (("objects", 0), ("largest share", 1)):
        d = [B[k][i] - A[k][i] for k in common]
        mean = sum(d) / len(d)
        sd = math.sqrt(sum((x - mean) ** 2 for x in d) / (len(d) - 1)) if len(d) > 1 else 0.0
        n, up, p = sign_test(d)
        print(
            f"{name}: mean B - A = {mean:+.4f} +- {sd / math.sqrt(len(d)):.4f} (SE); "
            f"B above A in {up} of {n} untied pairs (sign test p = {p:.3g}); "
            f"sign-flip permutation p = {sign_flip_p(d, rng):.3g}"
        )


def cells(path, args):
    out = defaultdict(lambda: ([], []))
    for row in csv.DictReader(open(path)):
        key = (float(row["alpha"]), float(row["beta"]))
        out[key][0].append(count(row, args.min_particles, args.jeans_fraction))
        out[key][1].append(float(row["largest_share"]))
    return out


def permutation_p(a, b, rng, rounds=20000):
    observed = abs(sum(a) / len(a) - sum(b) / len(b))
    pool = a + b
    hits = 0
    for _ in range(rounds):
        rng.shuffle(pool)
        x, y = pool[: len(a)], pool[len(a):]
        if abs(sum(x) / len(x) - sum(y) / len(y)) >= observed - 1e-12:
            hits += 1
    return (hits + 1) / (rounds + 1)


def sign_test(diffs):
    d = [x for x in diffs if x != 0]
    n, k = len(d), sum(1 for x in d if x > 0)
    tail = sum(math.comb(n, i) for i in range(0, min(k, n - k) + 1)) / 2 ** n
    return n, k, min(1.0, 2 * tail)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--min-particles", type=int, default=2)
    ap.add_argument("--jeans-fraction", type=float, default=0.1)
    ap.add_argument("--paired", action="store_true")
    args = ap.parse_args()
    A, B = cells(args.a, args), cells(args.b, args)
    rng = random.Random(1)
    common = sorted(set(A) & set(B), key=lambda k: (-k[1], -k[0]))
    print("alpha beta | objects A B p | largest share A B p")
    dn, ds, below = [], [], [0, 0]
    for key in common:
        (na, sa), (nb, sb) = A[key], B[key]
        pn = permutation_p(list(na), list(nb), rng)
        ps = permutation_p(list(sa), list(sb), rng)
        mna, mnb = sum(na) / len(na), sum(nb) / len(nb)
        msa, msb = sum(sa) / len(sa), sum(sb) / len(sb)
        dn.append(mnb - mna)
        ds.append(msb - msa)
        below[0] += pn < 0.05
        below[1] += ps < 0.05
        print(f"{key[0]:.2f} {key[1]:.2f} | {mna:.2f} {mnb:.2f} {pn:.3f} | {msa:.3f} {msb:.3f} {ps:.3f}  ({len(na)}, {len(nb)} seeds)")
    for name, d, k in (("objects", dn, 0), ("largest share", ds, 1)):
        n, up, p = sign_test(d)
        print(f"{name}: B above A in {up} of {n} cells (sign test p = {p:.3g}); {below[k]} of {len(common)} cells differ at p < 0.05")
    if args.paired:
        paired(args, rng)


if __name__ == "__main__":
    main()
