#!/usr/bin/env python3
"""REBOUND's work-precision rows, in `larson bench precision`'s CSV columns.

Runs one IC file (id,mass,x,y,z,vx,vy,vz; G = 1) in REBOUND (PyPI,
`pip install rebound numpy`) with direct ('basic') gravity and Plummer
softening, over a range of fixed leapfrog steps and IAS15 epsilons, and
writes one row per run: median wall time of the repeats (time.perf_counter
around the integrate call only) and the relative error of the softened
energy at the end, the quantity `larson bench precision --gravity-only`
reports. `larson bench precision --peer OUT.csv` draws these rows as dashed
curves beside ours.

Adapted from the REBOUND runner of the peer kit the comparison was made
with (the same build, timing and softened energy).

  python scripts/rebound_precision.py docs/ic/plummer-150.csv --eps 0.01 \\
      --t-end 1 --out docs/precision/plummer-150-rebound.csv
"""
import argparse
import csv
import math
import statistics
import sys
import time

import numpy as np
import rebound

COLUMNS = [
    "method", "param_name", "param", "wall_secs", "error", "position_rms",
    "objects", "largest_share", "objects_drift", "share_drift", "steps", "outcome",
]


def load_csv(path):
    data = np.atleast_1d(np.genfromtxt(path, delimiter=",", names=True, dtype=float))
    need = ["mass", "x", "y", "z", "vx", "vy", "vz"]
    missing = [k for k in need if k not in data.dtype.names]
    if missing:
        sys.exit(f"{path}: missing columns {missing}")
    m = np.ascontiguousarray(data["mass"])
    pos = np.ascontiguousarray(np.column_stack([data["x"], data["y"], data["z"]]))
    vel = np.ascontiguousarray(np.column_stack([data["vx"], data["vy"], data["vz"]]))
    return m, pos, vel


def energy(m, pos, vel, eps, block=256):
    """Softened total energy, blocked O(N^2), fsum over blocks."""
    n = len(m)
    ek = 0.5 * math.fsum(m * np.einsum("ij,ij->i", vel, vel))
    parts = []
    for i0 in range(0, n, block):
        i1 = min(n, i0 + block)
        d = pos[i0:i1, None, :] - pos[None, :, :]
        r2 = np.einsum("ijk,ijk->ij", d, d) + eps * eps
        idx = np.arange(i0, i1)
        r2[idx - i0, idx] = np.inf
        parts.append(float(np.sum(m[i0:i1, None] * m[None, :] / np.sqrt(r2))))
    return ek - 0.5 * math.fsum(parts)


def build(m, pos, vel, eps, integrator, value):
    sim = rebound.Simulation()
    sim.G = 1.0
    sim.gravity = "basic"
    sim.softening = eps
    for i in range(len(m)):
        sim.add(m=m[i], x=pos[i, 0], y=pos[i, 1], z=pos[i, 2],
                vx=vel[i, 0], vy=vel[i, 1], vz=vel[i, 2])
    if integrator == "leapfrog":
        sim.integrator = "leapfrog"
        sim.dt = value
    else:
        sim.integrator = "ias15"
        sim.dt = 1e-3  # the first trial step only
        sim.integrator.epsilon = value
    return sim


def run(m, pos, vel, eps, t_end, integrator, value):
    sim = build(m, pos, vel, eps, integrator, value)
    t0 = time.perf_counter()
    if integrator == "leapfrog":
        sim.steps(int(round(t_end / value)))
    else:
        sim.integrate(t_end, exact_finish_time=1)
    wall = time.perf_counter() - t0
    n = sim.N
    m1, x1, v1 = np.zeros(n), np.zeros((n, 3)), np.zeros((n, 3))
    sim.serialize_particle_data(m=m1, xyz=x1, vxvyvz=v1)
    return wall, (m1, x1, v1), int(sim.steps_done)


def floats(text):
    return [float(v) for v in text.split(",") if v]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("--eps", type=float, default=0.01, help="Plummer softening")
    ap.add_argument("--t-end", type=float, default=1.0, help="end time, code units")
    ap.add_argument("--dt", type=floats, default=floats("1e-2,3e-3,1e-3,3e-4,1e-4"),
                    help="comma-separated leapfrog steps")
    ap.add_argument("--epsilon", type=floats,
                    default=floats("1e-1,1e-2,1e-3,1e-4,1e-6,1e-9"),
                    help="comma-separated IAS15 epsilons")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", required=True, help="the CSV to write")
    a = ap.parse_args(argv)
    if a.repeats < 1:
        ap.error(f"--repeats {a.repeats}: at least 1")
    m0, p0, v0 = load_csv(a.csv)
    e0 = energy(m0, p0, v0, a.eps)
    runs = [("leapfrog", v) for v in a.dt] + [("ias15", v) for v in a.epsilon]
    with open(a.out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for integrator, value in runs:
            walls = []
            for _ in range(a.repeats):
                wall, (m1, x1, v1), steps = run(m0, p0, v0, a.eps, a.t_end, integrator, value)
                walls.append(wall)
            error = abs(energy(m1, x1, v1, a.eps) - e0) / abs(e0)
            row = [f"rebound-{integrator}", "dt" if integrator == "leapfrog" else "epsilon",
                   value, statistics.median(walls), error, "NaN", 0, "NaN", 0, "NaN",
                   steps, "ok"]
            w.writerow(row)
            f.flush()
            print(f"rebound {rebound.__version__} {integrator:8} {value:9.3e}  "
                  f"{statistics.median(walls):8.4f} s  error {error:.3e}  {steps} steps",
                  file=sys.stderr)


if __name__ == "__main__":
    main()
