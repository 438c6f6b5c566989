#!/usr/bin/python3
"""Figure 13 of the paper from palpate_virtual_wall's CSV: y(t) of the handle for Kd = 0, 5, 10."""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(src, dst):
    rows = list(csv.DictReader(open(src)))
    t = [float(r["t_s"]) for r in rows]
    wall = float(rows[0]["wall_y_m"])
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), sharey=True)
    for ax, key, label in zip(axes, ("y_Kd0_m", "y_Kd5_m", "y_Kd10_m"), ("Kd = 0", "Kd = 5", "Kd = 10")):
        ax.plot(t, [100 * float(r[key]) for r in rows], label="handle y")
        ax.axhline(100 * wall, color="k", linestyle="--", linewidth=0.8, label="wall")
        ax.set_title("Kp = 400 N/m, %s N·s/m" % label)
        ax.set_xlabel("t (s)")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("y in MTM base (cm)")
    axes[0].legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(dst, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
