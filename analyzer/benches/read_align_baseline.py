#!/usr/bin/env python3
"""Python baseline for the analyzer's read-and-align stage: the PyPI `mcap` reader with its
protobuf decoder, pandas, numpy. Reads every /leg/joints message of a recording, builds the
per-tick table and aligns each joint's angle to the hold grid (joint 1's sample times) by linear
interpolation. Prints the wall time.

    python3 analyzer/benches/read_align_baseline.py RUN.mcap
"""
import sys
import time

import numpy as np
import pandas as pd
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


def main(path):
    start = time.perf_counter()
    counts_per_rad = [None, None, None]
    rows = {"log_time": [], "t0": [], "t1": [], "t2": [], "c0": [], "c1": [], "c2": [], "d0": [], "d1": [], "d2": []}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for record in reader.iter_metadata():
            if record.name == "calibration":
                counts_per_rad = [float(record.metadata[f"joint{j}.counts_per_rad"]) for j in range(3)]
        f.seek(0)
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, _channel, message, proto in reader.iter_decoded_messages(topics=["/leg/joints"]):
            rows["log_time"].append(message.log_time)
            for j in range(3):
                rows[f"t{j}"].append(proto.sample_time_nanos[j])
                rows[f"c{j}"].append(proto.counts[j])
                rows[f"d{j}"].append(proto.duty[j])
    df = pd.DataFrame(rows)
    read = time.perf_counter()
    grid = (df["t0"].to_numpy() - df["t0"].iloc[0]) * 1e-9
    aligned = {}
    for j in range(3):
        t = (df[f"t{j}"].to_numpy() - df["t0"].iloc[0]) * 1e-9
        aligned[f"q{j}"] = np.interp(grid, t, df[f"c{j}"].to_numpy() / counts_per_rad[j])
    out = pd.DataFrame({"time_s": grid, **aligned})
    done = time.perf_counter()
    print(f"python: {len(out)} ticks, read {read - start:.2f} s, align {done - read:.2f} s, total {done - start:.2f} s")
    print(f"python_read_align_secs={done - start:.4f}")


if __name__ == "__main__":
    main(sys.argv[1])
