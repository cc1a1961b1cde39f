"""Scatter of `brainshift sweep speed-accuracy`: mean intraop time (s, log scale) against
mean landmark error after correction (mm), tumor on the left and vessels on the right, one
numbered point per configuration (the key beside the panels: the points crowd near the
default), the Pareto front of our configurations on each error (no other one is both
faster and more accurate) joined, the default circled, the rigid baseline and elastix as
reference points, and the error before correction as a line.
Usage: /usr/bin/python3 plot_speed_accuracy.py speed_accuracy.csv speed_accuracy.png"""
import csv
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = list(csv.DictReader(open(sys.argv[1])))
for r in rows:
    r["t"] = float(r["intraop_seconds"])
ours = [r for r in rows if r["is_reference"] == "0"]
references = [r for r in rows if r["is_reference"] == "1"]


def pareto_front(points, error):
    return sorted((r for r in points if not any((o["t"] <= r["t"] and float(o[error]) < float(r[error])) or
                                                (o["t"] < r["t"] and float(o[error]) <= float(r[error]))
                                                for o in points)),
                  key=lambda r: r["t"])


fig, axes = plt.subplots(1, 2, figsize=(13, 6))
for ax, error, before, what in ((axes[0], "tumor_mm", "tumor_before_mm", "tumor"),
                                (axes[1], "vessel_mm", "vessel_before_mm", "vessel")):
    ax.scatter([r["t"] for r in ours], [float(r[error]) for r in ours], color="tab:blue",
               label="our configurations")
    front = pareto_front(ours, error)
    ax.plot([r["t"] for r in front], [float(r[error]) for r in front], color="tab:blue", linestyle="--",
            label="Pareto front")
    for k, r in enumerate(ours, start=1):
        ax.annotate(str(k), (r["t"], float(r[error])), textcoords="offset points", xytext=(4, 3), fontsize=8)
        if r["is_default"] == "1":
            ax.scatter([r["t"]], [float(r[error])], s=220, facecolors="none", edgecolors="red", linewidths=2,
                       label="default")
    for r, color in zip(references, ["tab:orange", "tab:green", "tab:purple"]):
        ax.scatter([r["t"]], [float(r[error])], marker="s", color=color, label=r["description"])
    if rows:
        ax.axhline(float(rows[0][before]), color="grey", linestyle=":", label="before correction")
    ax.set_xscale("log")
    ax.set_xlabel("intraop time (s, mean over cases)")
    ax.set_ylabel("%s landmark error after correction (mm, mean over cases)" % what)
    ax.legend(fontsize=8, loc="upper right")
key = "\n".join("%d  %s" % (k, r["configuration"]) for k, r in enumerate(ours, start=1))
fig.text(0.835, 0.5, key, fontsize=8, family="monospace", va="center")
fig.suptitle("speed against accuracy (%s cases); time: volumes loaded to outputs written "
             "(elastix: registration and field inversion only)" % (rows[0]["cases"] if rows else 0), fontsize=10)
fig.tight_layout(rect=(0, 0, 0.83, 0.95))
fig.savefig(sys.argv[2], dpi=110)
