"""Assert on the object count a larson recording holds at a time, from Python.

The same question asked of both formats: the `.rrd` through rerun-sdk 0.36.3
(`rerun.experimental.RrdReader`), the `.mcap` through the PyPI `mcap` reader
(its `summary` topic is JSON). Run it with

    pip install rerun-sdk==0.36.3 mcap pytest
    LARSON=target/debug/larson pytest examples/python

`LARSON` names the binary (default `target/debug/larson`); the test records
fig2 to 3.0 t_ff into a temporary folder first.
"""

import json
import os
import subprocess

import pytest

LARSON = os.environ.get("LARSON", "target/debug/larson")
T = 3.0


def summary_rrd(path):
    """(step, time in t_ff, object count) for every recorded step of a `.rrd`."""
    import rerun.experimental as rx

    rows = []
    stream = rx.RrdReader(str(path)).store().stream().filter(content="/summary")
    for chunk in stream.to_chunks():
        batch = chunk.to_record_batch()
        # Each per-step value is a list of one value: the count as an
        # unsigned integer ([3]; [3.0] in recordings made before larson
        # wrote counts as integers), the time as a float.
        for step, t, n in zip(
            batch.column("step").to_pylist(),
            batch.column("time_tff").to_pylist(),
            batch.column("object_count").to_pylist(),
        ):
            rows.append((step, t[0], int(n[0])))
    return sorted(rows)


def summary_mcap(path):
    """(step, time in t_ff, object count) for every recorded step of a `.mcap`."""
    from mcap.reader import make_reader

    rows = []
    with open(path, "rb") as f:
        for _, _, message in make_reader(f).iter_messages(topics=["summary"]):
            s = json.loads(message.data)
            rows.append((s["step"], s["time_tff"], s["object_count"]))
    return sorted(rows)


def at(rows, t):
    """The last recorded step at or before `t` (as `larson inspect --at`)."""
    before = [r for r in rows if r[1] <= t + 1e-9]
    return before[-1]


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    d = tmp_path_factory.mktemp("rec")
    rrd, mcap = d / "fig2.rrd", d / "fig2.mcap"
    subprocess.run(
        [LARSON, "run", "--scene", "fig2", "--t-end", str(T), "--quiet",
         "--out", str(rrd), "--out", str(mcap)],
        check=True, stdout=subprocess.DEVNULL,
    )
    return rrd, mcap


def inspect(path, t):
    out = subprocess.run(
        [LARSON, "inspect", str(path), "--at", str(t), "--json"],
        check=True, capture_output=True, text=True,
    ).stdout
    return json.loads(out)


def test_the_rrd_holds_the_object_count_larson_inspect_reports(recordings):
    rrd, _ = recordings
    step, t, objects = at(summary_rrd(rrd), T)
    expected = inspect(rrd, T)
    assert objects >= 1, "fig2 holds an object by 3.0 t_ff (its first forms at 2.03)"
    assert (step, objects) == (expected["step"], expected["object_count"])
    assert t == expected["time_tff"]


def test_both_formats_hold_the_same_counts_step_for_step(recordings):
    rrd, mcap = recordings
    a, b = summary_rrd(rrd), summary_mcap(mcap)
    assert len(a) > 100
    assert a == b
