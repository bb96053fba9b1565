#!/usr/bin/env python3
"""The paper's Figures 4-7 from the model: joint angles and velocities, and O2, O3, O4 over 0-5 s.

    python3 docs/figures/paper_figures.py [--csv FILE] [--out docs/figures/paper-figures-4-7.png]

Without --csv it runs `analyzer simulate --preset paper --dt-out 0.01` (the paper's case).
"""
import argparse
import csv
import io
import subprocess
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def load(args):
    if args.csv:
        text = Path(args.csv).read_text()
    else:
        text = subprocess.run(
            ["cargo", "run", "--quiet", "--release", "-p", "analyzer", "--", "simulate",
             "--preset", "paper", "--dt-out", "0.01"],
            cwd=ROOT, check=True, capture_output=True, text=True).stdout
    rows = list(csv.DictReader(io.StringIO(text)))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--csv")
    parser.add_argument("--out", default=str(ROOT / "docs/figures/paper-figures-4-7.png"))
    args = parser.parse_args()
    d = load(args)
    t = d["t_s"]
    fig, ax = plt.subplots(2, 3, figsize=(15, 8), constrained_layout=True)
    fig.suptitle("Mini-Bot leg, paper's case (q0 = (0, -pi, 0), zero torque, g = 0.98 m/s^2)")
    for j in (1, 2, 3):
        ax[0, 0].plot(t, d[f"theta{j}_rad"], label=f"theta{j}")
        ax[0, 1].plot(t, d[f"theta{j}_dot_rad_s"], label=f"theta{j} dot")
    ax[0, 0].set(title="Fig. 4a: joint angles", xlabel="t (s)", ylabel="rad")
    ax[0, 1].set(title="Fig. 4b: joint velocities", xlabel="t (s)", ylabel="rad/s")
    for i, (point, fig_no) in enumerate((("o2", 5), ("o3", 6), ("o4", 7))):
        a = ax[0, 2] if i == 0 else ax[1, i - 1]
        a.plot(t, d[f"{point}_x_m"], label="x")
        a.plot(t, d[f"{point}_y_m"], label="y")
        a.set(title=f"Fig. {fig_no}: position of {point.upper()}", xlabel="t (s)", ylabel="m")
    ax[1, 2].plot(d["o4_x_m"], d["o4_y_m"], lw=0.8, label="O4 path")
    ax[1, 2].plot(d["o3_x_m"], d["o3_y_m"], lw=0.8, label="O3 path")
    ax[1, 2].set(title="Link-end paths in the leg plane", xlabel="x (m)", ylabel="y (m)", aspect="equal")
    for a in ax.flat:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.savefig(args.out, dpi=90)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
