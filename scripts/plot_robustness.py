"""Heatmaps of `brainshift sweep robustness` (paper Fig. 12): median mean landmark error
(mm) per cell, vessels removed (rows) x points added (columns), our method and the rigid
baseline side by side; cells where a method ends worse than it started are hatched.
Usage: /usr/bin/python3 plot_robustness.py robustness.csv robustness.png"""
import csv
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = list(csv.DictReader(open(sys.argv[1])))
removed = sorted({float(r["removed_percent"]) for r in rows})
added = sorted({float(r["added_percent"]) for r in rows})
fig, axes = plt.subplots(2, 2, figsize=(10, 8))
for col, method in enumerate(["biomechanical", "rigid"]):
    for row, (key, before_key, title) in enumerate([("vessel_mm", "vessel_before_mm", "vessel"),
                                                    ("tumor_mm", "tumor_before_mm", "tumor")]):
        grid = [[0.0] * len(added) for _ in removed]
        worse = [[False] * len(added) for _ in removed]
        for r in rows:
            if r["method"] != method:
                continue
            i, j = removed.index(float(r["removed_percent"])), added.index(float(r["added_percent"]))
            grid[i][j] = float(r[key])
            worse[i][j] = float(r[key]) > float(r[before_key])
        ax = axes[row][col]
        image = ax.imshow(grid, origin="lower", cmap="viridis", vmin=0,
                          vmax=max(float(r[before_key]) for r in rows) * 1.5)
        for i in range(len(removed)):
            for j in range(len(added)):
                ax.text(j, i, f"{grid[i][j]:.1f}" + ("*" if worse[i][j] else ""), ha="center", va="center",
                        color="white", fontsize=8)
        ax.set_xticks(range(len(added)), [f"{a:.0f}" for a in added])
        ax.set_yticks(range(len(removed)), [f"{r:.0f}" for r in removed])
        ax.set_xlabel("points added (%)")
        ax.set_ylabel("vessels removed (%)")
        ax.set_title(f"{method}: {title} error (mm; * = worse than before)")
        fig.colorbar(image, ax=ax)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=100)
