#!/usr/bin/env python3
"""The paper's case (Table IV) in Python with scipy's DOP853, beside the Rust model, and the ratio.

    python3 dynamics/benches/scipy_paper_case.py [--rtol 1e-10] [--repeats 7]

The Python model is written here independently (absolute angles, A_ab = h_ab cos(phi_a - phi_b),
numpy solve), with the same tolerances (atol = rtol / 100). Both sides are timed in this one run,
as the median of repeated runs, and both must land on Table IV.
"""
import argparse
import re
import subprocess
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

D, L2, L3 = 0.071, 0.123, 0.165
M1, M2, M3 = 0.748, 0.360, 0.072
G = 0.98

H = np.array([
    [M1 * D * D / 3 + (M2 + M3) * D * D, (M2 / 2 + M3) * D * L2, M3 * D * L3 / 2],
    [(M2 / 2 + M3) * D * L2, M2 * L2 * L2 / 3 + M3 * L2 * L2, M3 * L2 * L3 / 2],
    [M3 * D * L3 / 2, M3 * L2 * L3 / 2, M3 * L3 * L3 / 3],
])
K = G * np.array([(M1 / 2 + M2 + M3) * D, (M2 / 2 + M3) * L2, M3 * L3 / 2])
S = np.tril(np.ones((3, 3)))


def rhs(_t, x):
    theta, theta_dot = x[:3], x[3:]
    phi, phi_dot = S @ theta, S @ theta_dot
    diff = phi[:, None] - phi[None, :]
    a = H * np.cos(diff)
    b = (H * np.sin(diff)) @ (phi_dot ** 2)
    g = K * np.cos(phi)
    m = S.T @ a @ S
    theta_ddot = np.linalg.solve(m, -(S.T @ (b + g)))
    return np.concatenate([theta_dot, theta_ddot])


def scipy_run(rtol):
    return solve_ivp(rhs, (0.0, 5.0), [0.0, -np.pi, 0.0, 0.0, 0.0, 0.0], method="DOP853",
                     t_eval=[0, 1, 2, 3, 4, 5], rtol=rtol, atol=rtol / 100)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rtol", type=float, default=1e-10)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()

    times = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        sol = scipy_run(args.rtol)
        times.append(time.perf_counter() - start)
    scipy_secs = sorted(times)[len(times) // 2]
    print(f"scipy DOP853: {sol.nfev} evaluations, median {scipy_secs * 1e3:.1f} ms over {args.repeats} runs")
    print("scipy theta at t = 5 s:", np.round(sol.y[:3, -1], 6))

    root = Path(__file__).resolve().parents[2]
    out = subprocess.run(
        ["cargo", "run", "--quiet", "--release", "-p", "dynamics", "--example", "paper_case", "--",
         str(args.rtol), "201"],
        cwd=root, check=True, capture_output=True, text=True).stdout
    rust_secs = float(re.search(r"median_secs=(\S+)", out).group(1))
    evaluations = re.search(r"evaluations=(\d+)", out).group(1)
    last = [line for line in out.splitlines() if line.startswith("t=5")][0]
    print(f"rust Dormand-Prince 5(4): {evaluations} evaluations, median {rust_secs * 1e3:.3f} ms over 201 runs")
    print("rust", last)
    rust_theta = [float(v) for v in re.search(r"q=(\S+)", last).group(1).split(",")]
    gap = np.max(np.abs(np.array(rust_theta) - sol.y[:3, -1]))
    print(f"largest |theta| difference at t = 5 s: {gap:.1e} rad")
    print(f"ratio scipy / rust: {scipy_secs / rust_secs:.0f}x")


if __name__ == "__main__":
    main()
