"""Decodes a larson .mcap with the PyPI `mcap` reader and the protobuf schema
the file itself carries (foxglove.PointCloud), independently of larson's own
reader, and checks the last `world/gas` point cloud against the gas positions
of the run's final state (`larson run --final-state FILE.csv`): every gas
particle, in id order, at its position rounded to float32.

    python scripts/check_mcap_cloud.py RUN.mcap FINAL.csv

Exits 0 when they agree, 1 (naming the first difference) otherwise.
Needs: pip install mcap mcap-protobuf-support protobuf
"""

import csv
import struct
import sys

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


def last_cloud(path):
    """The last foxglove.PointCloud on world/gas: (log time, points)."""
    last = None
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, cloud in reader.iter_decoded_messages(topics=["world/gas"]):
            if schema.name != "foxglove.PointCloud":
                sys.exit(f"world/gas has schema {schema.name}, not foxglove.PointCloud")
            last = (message.log_time, cloud)
    if last is None:
        sys.exit(f"{path}: no world/gas messages")
    log_time, cloud = last
    offsets = {f.name: f.offset for f in cloud.fields}
    if cloud.point_stride <= 0 or len(cloud.data) % cloud.point_stride:
        sys.exit(f"bad point stride {cloud.point_stride} for {len(cloud.data)} bytes")
    points = []
    for k in range(len(cloud.data) // cloud.point_stride):
        base = k * cloud.point_stride
        points.append(
            tuple(struct.unpack_from("<f", cloud.data, base + offsets[c])[0] for c in "xyz")
        )
    return log_time, points


def final_gas(path):
    """Gas positions of the final state (bodies of one particle), float32-rounded."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    f32 = lambda x: struct.unpack("<f", struct.pack("<f", float(x)))[0]
    if rows and "particles" in rows[0]:
        gas = [r for r in rows if int(r["particles"]) == 1]
    else:  # an IC-style file without the column: gas has the smallest mass
        smallest = min(float(r["mass"]) for r in rows)
        gas = [r for r in rows if float(r["mass"]) < smallest * 1.5]
    gas.sort(key=lambda r: int(r["id"]))
    return [tuple(f32(r[c]) for c in "xyz") for r in gas]


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    log_time, cloud = last_cloud(sys.argv[1])
    gas = final_gas(sys.argv[2])
    if len(cloud) != len(gas):
        print(f"the last cloud holds {len(cloud)} points, the final state {len(gas)} gas particles")
        sys.exit(1)
    for k, (a, b) in enumerate(zip(cloud, gas)):
        if a != b:
            print(f"point {k}: cloud {a} against final state {b}")
            sys.exit(1)
    print(f"ok: the last world/gas cloud (t = {log_time / 1e9:.4f} t_ff) holds the {len(gas)} "
          "gas particles of the final state, position for position")


if __name__ == "__main__":
    main()
