#!/usr/bin/env python3
"""REBOUND's cost of one pair of direct gravity, in ns: the peer beside
`larson bench forces` and scripts/peer/pairloop.c (docs/speed-and-accuracy.md).

Runs an IC file (larson's CSV: id,mass,x,y,z,vx,vy,vz; G = 1) in REBOUND
(PyPI: `pip install rebound numpy`, in a venv) with direct ('basic') gravity,
Plummer softening and a fixed leapfrog step, and prints one JSON line: the
median wall time (time.perf_counter around the steps only) over N(N-1)/2 pairs
a step, as `ns_per_pair`, with every repeat's value.

  python3 scripts/peer/rebound_pairs.py docs/ic/plummer-1000.csv --eps 0.01 \\
      --dt 1e-3 --steps 200 --repeats 3
"""
import argparse
import json
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from rebound_precision import build, load_csv  # noqa: E402  (the same IC reader and set-up)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("--eps", type=float, default=0.01, help="Plummer softening")
    ap.add_argument("--dt", type=float, default=1e-3, help="leapfrog step, code units")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    if a.steps < 1 or a.repeats < 1:
        ap.error(f"--steps {a.steps}, --repeats {a.repeats}: each at least 1")
    m, pos, vel = load_csv(a.csv)
    n = len(m)
    pairs = n * (n - 1) / 2.0
    values = []
    for _ in range(a.repeats):
        sim = build(m, pos, vel, a.eps, "leapfrog", a.dt)
        t0 = time.perf_counter()
        sim.steps(a.steps)
        values.append((time.perf_counter() - t0) * 1e9 / (a.steps * pairs))
    import rebound
    print(json.dumps({
        "code": f"REBOUND {rebound.__version__}", "n": n, "steps": a.steps,
        "ns_per_pair": statistics.median(values), "ns_per_pair_all": values,
    }))


if __name__ == "__main__":
    main()
