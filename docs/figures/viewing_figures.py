#!/usr/bin/env python3
"""What the Foxglove layout shows, drawn with matplotlib from a real `--mcap-out` file.

    python3 docs/figures/viewing_figures.py ANALYSIS.mcap [--out-dir docs/figures]

Writes `foxglove-plots.png` (the layout's four Plot panels: per joint the commanded duty, the
measured and the predicted angles, and the k-step-ahead errors) and `leg-3d.png` (the 3D panel's
two legs: the measured chain from `/tf` and the predicted one from `/analysis/tf`, composed here
from the messages' transforms, at a few instants). The messages are read with the PyPI `mcap`
reader and decoded with the file's own protobuf schemas. These are NOT screenshots of Foxglove or
Rerun (no GPU or display here): they plot the same message paths and frames the layout uses.

The committed figures come from:

    recorder --out run.mcap --backend sim --sim-fast --duration 5 --profile chirp \
        --amplitude 0.4 --frequency 0.5 --chirp-to 3 --sim-noise-counts 1 --seed 7
    analyzer run.mcap --no-rerun --mcap-out analysis.mcap
"""
import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap_protobuf.decoder import DecoderFactory  # noqa: E402

JOINTS = ["M1 hip_roll", "M2 hip_pitch", "M3 knee"]
CHAIN = ["hip", "thigh", "knee", "foot"]


def read(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(ch.topic, msg.log_time, dec)
                for _, ch, msg, dec in reader.iter_decoded_messages()]


def quat_matrix(q):
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def chain_points(tf, prefix):
    """Positions of hip, thigh, knee, foot in `body`, composing the message's transforms."""
    by_child = {t.child_frame_id: t for t in tf.transforms}

    def body_from(frame):
        if frame == "body":
            return np.eye(3), np.zeros(3)
        t = by_child[frame]
        r_parent, p_parent = body_from(t.parent_frame_id)
        v = np.array([t.translation.x, t.translation.y, t.translation.z])
        return r_parent @ quat_matrix(t.rotation), p_parent + r_parent @ v

    return np.array([body_from(prefix + f)[1] for f in CHAIN])


def plots(messages, out):
    joints = [(lt, d) for t, lt, d in messages if t == "/leg/joints"]
    rows = [(lt, d) for t, lt, d in messages if t == "/analysis/joints"]
    t0 = joints[0][0]
    tj = (np.array([lt for lt, _ in joints]) - t0) * 1e-9
    ta = (np.array([lt for lt, _ in rows]) - t0) * 1e-9
    fig, axes = plt.subplots(4, 1, figsize=(9, 9.5), sharex=True)
    for j, ax in enumerate(axes[:3]):
        ax.plot(tj, [d.duty[j] for _, d in joints], color="#9e9e9e", lw=1, label="commanded duty")
        ax.plot(tj, [d.q_rad[j] for _, d in joints], color="#1f77b4", lw=1.4, label="measured q (rad)")
        ax.plot(ta, [d.q_pred_rad[j] for _, d in rows], color="#ff7f0e", lw=1.2,
                label="predicted q, k-step (rad)")
        ax.plot(ta, [d.q_open_loop_rad[j] for _, d in rows], color="#2ca02c", lw=1, ls="--",
                label="predicted q, open loop (rad)")
        ax.set_title(f"{JOINTS[j]}: /leg/joints.duty[{j}], .q_rad[{j}], "
                     f"/analysis/joints.q_pred_rad[{j}], .q_open_loop_rad[{j}]", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper left", ncol=2)
    for j in range(3):
        axes[3].plot(ta, [d.q_error_rad[j] for _, d in rows], lw=1, label=JOINTS[j])
    axes[3].set_title("k-step-ahead error: /analysis/joints.q_error_rad[0..2] (rad)", fontsize=9)
    axes[3].legend(fontsize=8, loc="upper left", ncol=3)
    axes[3].grid(alpha=0.3)
    axes[3].set_xlabel("log time since the first tick (s)")
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    print(f"wrote {out}")


def leg_3d(messages, out):
    measured = [(lt, d) for t, lt, d in messages if t == "/tf"]
    predicted = {lt: d for t, lt, d in messages if t == "/analysis/tf"}
    t0 = measured[0][0]
    picks = [measured[int(i)] for i in np.linspace(len(measured) * 0.1, len(measured) - 1, 4)]
    fig = plt.figure(figsize=(12, 3.6))
    for i, (lt, tf) in enumerate(picks):
        ax = fig.add_subplot(1, 4, i + 1, projection="3d")
        for pts, color, width, label in [
            (chain_points(tf, ""), "#1f77b4", 5, "measured (/tf)"),
            (chain_points(predicted[lt], "predicted/"), "#ff7f0e", 2, "predicted (/analysis/tf)"),
        ]:
            pts = np.vstack([np.zeros(3), pts])
            ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "-o", color=color, lw=width, ms=3,
                    label=label)
        ax.set_xlim(-0.3, 0.3)
        ax.set_ylim(-0.3, 0.3)
        ax.set_zlim(-0.35, 0.1)
        ax.set_box_aspect((1, 1, 0.75))
        ax.view_init(elev=15, azim=-60)
        ax.set_title(f"t = {(lt - t0) * 1e-9:.2f} s", fontsize=9)
        ax.tick_params(labelsize=6)
        ax.set_xlabel("x (m)", fontsize=7)
        ax.set_ylabel("y (m)", fontsize=7)
        if i == 0:
            ax.legend(fontsize=7, loc="upper left")
    fig.suptitle("The leg in frame `body`: hip → thigh → knee → foot, as the 3D panel's "
                 "frames place it", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    print(f"wrote {out}")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("analysis")
    p.add_argument("--out-dir", default=str(Path(__file__).resolve().parent))
    args = p.parse_args()
    messages = read(args.analysis)
    out = Path(args.out_dir)
    plots(messages, out / "foxglove-plots.png")
    leg_3d(messages, out / "leg-3d.png")


if __name__ == "__main__":
    main()
