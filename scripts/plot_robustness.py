"""Charts of `brainshift sweep robustness`.

grid truth_skeleton (robustness.csv, the paper's Fig. 12): heatmaps of the median mean
landmark error (mm) per cell, vessels removed (rows) x points added (columns) by the
§7.2.2 noise model on the phantom's true vessel tree, our method and the rigid baseline
side by side; '*' marks a cell worse than before, 'F n/m' the cells with n of m draws
failed (counted as no correction). A third row, when the CSV has it: the error on the true
tree's nodes in the US view.
grid extraction (robustness_extraction.csv): the landmark errors against the Doppler
threshold factor of the product's own extraction, both methods, the preop error dashed;
failed draws are marked with a red cross.
Usage: /usr/bin/python3 plot_robustness.py CSV PNG"""
import csv
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

METHODS = ["biomechanical", "rigid"]
ERRORS = [("vessel_mm", "vessel_before_mm", "vessel landmark"), ("tumor_mm", "tumor_before_mm", "tumor landmark")]


def errors_of(rows):
    if all(r.get("vessel_view_mm") for r in rows):
        return ERRORS + [("vessel_view_mm", "vessel_view_before_mm", "vessel tree in view")]
    return ERRORS


def truth_grid(rows, png):
    removed = sorted({float(r["removed_percent"]) for r in rows})
    added = sorted({float(r["added_percent"]) for r in rows})
    errors = errors_of(rows)
    fig, axes = plt.subplots(len(errors), 2, figsize=(10, 4 * len(errors)), squeeze=False)
    for col, method in enumerate(METHODS):
        for row, (key, before_key, title) in enumerate(errors):
            grid = [[0.0] * len(added) for _ in removed]
            labels = [[""] * len(added) for _ in removed]
            for r in rows:
                if r["method"] != method:
                    continue
                i, j = removed.index(float(r["removed_percent"])), added.index(float(r["added_percent"]))
                grid[i][j] = float(r[key])
                labels[i][j] = f"{grid[i][j]:.1f}" + ("*" if float(r[key]) > float(r[before_key]) else "")
                if int(r["failed_draws"]) > 0:
                    labels[i][j] += f"\nF {r['failed_draws']}/{r['draws']}"
            ax = axes[row][col]
            image = ax.imshow(grid, origin="lower", cmap="viridis", vmin=0,
                              vmax=max(float(r[before_key]) for r in rows) * 1.5)
            for i in range(len(removed)):
                for j in range(len(added)):
                    ax.text(j, i, labels[i][j], ha="center", va="center", color="white", fontsize=8)
            ax.set_xticks(range(len(added)), [f"{a:.0f}" for a in added])
            ax.set_yticks(range(len(removed)), [f"{r:.0f}" for r in removed])
            ax.set_xlabel("spurious points added (%)")
            ax.set_ylabel("true vessels removed (%)")
            ax.set_title(f"{method}: {title} error (mm; * worse than before)", fontsize=9)
            fig.colorbar(image, ax=ax)
    fig.suptitle("Fig. 12 grid: the phantom's true vessel tree with the §7.2.2 noise model "
                 "(footprint from the B-mode extraction)", fontsize=10)
    fig.tight_layout()
    fig.savefig(png, dpi=100)


def extraction_grid(rows, png):
    errors = errors_of(rows)
    fig, axes = plt.subplots(1, len(errors), figsize=(5 * len(errors), 4), squeeze=False)
    for col, (key, before_key, title) in enumerate(errors):
        ax = axes[0][col]
        for method in METHODS:
            mine = sorted((r for r in rows if r["method"] == method), key=lambda r: float(r["threshold_factor"]))
            xs = [float(r["threshold_factor"]) for r in mine]
            ax.plot(xs, [float(r[key]) for r in mine], marker="o", label=method)
            failed = [r for r in mine if int(r["failed_draws"]) > 0]
            ax.plot([float(r["threshold_factor"]) for r in failed], [float(r[key]) for r in failed], "rx",
                    markersize=10, label=None if not failed else f"{method}: failed")
        ax.axhline(float(rows[0][before_key]), linestyle="--", color="grey", label="before")
        ax.set_xlabel("Doppler threshold / automatic threshold")
        ax.set_ylabel(f"mean {title} error (mm)")
        ax.set_title(f"{title}: the product's Doppler extraction", fontsize=9)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=100)


rows = list(csv.DictReader(open(sys.argv[1])))
if not rows:
    sys.exit("no rows in " + sys.argv[1])
(truth_grid if rows[0]["grid"] == "truth_skeleton" else extraction_grid)(rows, sys.argv[2])
