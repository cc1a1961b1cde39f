"""Scatter of `brainshift sweep speed-accuracy`: mean intraop time (s, log scale) against
mean tumor landmark error (mm) per configuration, the Pareto front of our configurations
(no other one is both faster and more accurate) joined, the default highlighted, the rigid
baseline and elastix as reference points, and the error before correction as a line.
Usage: /usr/bin/python3 plot_speed_accuracy.py speed_accuracy.csv speed_accuracy.png"""
import csv
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = list(csv.DictReader(open(sys.argv[1])))
for r in rows:
    r["t"] = float(r["intraop_seconds"])
    r["e"] = float(r["tumor_mm"])
ours = [r for r in rows if r["is_reference"] == "0"]
references = [r for r in rows if r["is_reference"] == "1"]
front = sorted((r for r in ours if not any((o["t"] <= r["t"] and o["e"] < r["e"]) or
                                           (o["t"] < r["t"] and o["e"] <= r["e"]) for o in ours)),
               key=lambda r: r["t"])

fig, ax = plt.subplots(figsize=(9, 6))
ax.scatter([r["t"] for r in ours], [r["e"] for r in ours], color="tab:blue", label="our configurations")
ax.plot([r["t"] for r in front], [r["e"] for r in front], color="tab:blue", linestyle="--", label="Pareto front")
for r in ours:
    ax.annotate(r["configuration"], (r["t"], r["e"]), textcoords="offset points", xytext=(5, 4), fontsize=8)
for r in ours:
    if r["is_default"] == "1":
        ax.scatter([r["t"]], [r["e"]], s=220, facecolors="none", edgecolors="red", linewidths=2, label="default")
for r, color in zip(references, ["tab:orange", "tab:green", "tab:purple"]):
    ax.scatter([r["t"]], [r["e"]], marker="s", color=color, label=r["description"])
if rows:
    ax.axhline(float(rows[0]["tumor_before_mm"]), color="grey", linestyle=":", label="before correction")
ax.set_xscale("log")
ax.set_xlabel("intraop time (s, mean over cases): volumes loaded to outputs written; "
              "elastix: registration and field inversion only")
ax.set_ylabel("tumor landmark error after correction (mm, mean over cases)")
ax.set_title("speed against accuracy (%s cases)" % (rows[0]["cases"] if rows else 0))
ax.legend(fontsize=8, loc="upper right")
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
