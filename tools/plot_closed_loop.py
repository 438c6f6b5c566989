#!/usr/bin/python3
"""Plots a closed-loop run folder (written by palpate_monitor --out DIR):
  tip_path.png        the SPR centre (tool tip) and the proxy over the scene, side (x–z) and top (x–y) views
  contact_force.png   penetration depth and haptic force magnitude over time

usage: plot_closed_loop.py RUN_DIR
"""
import csv
import glob
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def read_obj(path):
    v = []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                v.append(tuple(float(x) for x in line.split()[1:4]))
    return v


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    run = sys.argv[1]
    contact = read_csv(os.path.join(run, "contact.csv"))
    wrench = read_csv(os.path.join(run, "wrench.csv"))
    if not contact:
        sys.exit(f"{run}/contact.csv has no samples")
    t0 = float(contact[0]["t_rx_s"])
    mm = lambda r, k: 1e3 * float(r[k])

    fig, (side, top) = plt.subplots(1, 2, figsize=(12, 5))
    for path in sorted(glob.glob(os.path.join(run, "scene_*.obj"))):
        name = os.path.basename(path)[6:-4]
        v = read_obj(path)
        slab = [p for p in v if abs(p[1]) < 0.004]  # a 8 mm slab around y = 0 for the side view
        side.scatter([1e3 * p[0] for p in slab], [1e3 * p[2] for p in slab], s=1, alpha=0.4, label=f"{name} (|y| < 4 mm)")
        top.scatter([1e3 * p[0] for p in v[::3]], [1e3 * p[1] for p in v[::3]], s=0.5, alpha=0.2, label=name)
    for ax, (a, b) in ((side, ("x", "z")), (top, ("x", "y"))):
        ax.plot([mm(r, "tip_" + a) for r in contact], [mm(r, "tip_" + b) for r in contact], "k-", lw=0.8,
                label="tool tip (SPR centre)")
        ax.plot([mm(r, "proxy_" + a) for r in contact], [mm(r, "proxy_" + b) for r in contact], "r-", lw=0.8,
                label="proxy (held outside)")
        ax.set_xlabel(f"{a} (mm, PSM1_base)")
        ax.set_ylabel(f"{b} (mm, PSM1_base)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    side.set_title("side view: tip path over the scene")
    top.set_title("top view")
    side.legend(fontsize=7, loc="lower left", markerscale=5)
    fig.tight_layout()
    fig.savefig(os.path.join(run, "tip_path.png"), dpi=110)

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    ax1.plot([float(r["t_rx_s"]) - t0 for r in contact], [mm(r, "depth") for r in contact], lw=0.8)
    ax1.set_ylabel("penetration |δx| (mm)")
    ax1.grid(True, alpha=0.3)
    ax2.plot([float(r["t_rx_s"]) - t0 for r in wrench],
             [math.sqrt(sum(float(r[k]) ** 2 for k in ("f_x", "f_y", "f_z"))) for r in wrench], "C1", lw=0.8)
    ax2.set_ylabel("haptic force |F_M| (N)")
    ax2.set_xlabel("time (s)")
    ax2.grid(True, alpha=0.3)
    ax1.set_title("penetration and force at the MTM over time")
    fig.tight_layout()
    fig.savefig(os.path.join(run, "contact_force.png"), dpi=110)
    print(f"plots: {run}/tip_path.png {run}/contact_force.png")


if __name__ == "__main__":
    main()
