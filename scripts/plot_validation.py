"""Chart of `brainshift validate`: per case, the tumor and vessel landmark errors before
correction (grey) and after each method (one colour per method; "not run" rows left out),
and, when the rows have it, the error on the true vessel tree's nodes in the US view.
Usage: /usr/bin/python3 plot_validation.py validation.csv validation.png"""
import csv
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = [r for r in csv.DictReader(open(sys.argv[1])) if r["status"] not in ("not run", "missing")]
cases = sorted({r["case"] for r in rows}, key=[r["case"] for r in rows].index)
order = ["ours", "rigid", "elastix", "ours-true-vessels", "ours-shown-vessels", "ours-2d", "rigid-2d"]  # the last two: --sweep 2d
methods = sorted({r["method"] for r in rows}, key=order.index)
colours = {"ours": "tab:blue", "rigid": "tab:orange", "elastix": "tab:green", "ours-true-vessels": "tab:purple",
           "ours-shown-vessels": "tab:pink", "ours-2d": "tab:cyan", "rigid-2d": "tab:brown"}
panels = {"tumor": "tumor landmark", "vessel": "vessel landmark", "vessel_view": "vessel tree in US view"}
if not all(r.get("vessel_view_after_mm") for r in rows):
    del panels["vessel_view"]
fig, axes = plt.subplots(len(panels), 1, figsize=(max(8, 1.2 * len(cases)), 4 * len(panels)), sharex=True)
width = 0.8 / (len(methods) + 1)
for ax, what in zip(axes, panels):
    for i, case in enumerate(cases):
        mine = [r for r in rows if r["case"] == case]
        if mine:
            ax.bar(i, float(mine[0][what + "_before_mm"]), width, color="lightgrey",
                   label="before" if i == 0 else None)
        for k, method in enumerate(methods):
            for r in mine:
                if r["method"] == method:
                    ax.bar(i + (k + 1) * width, float(r[what + "_after_mm"]), width, color=colours[method],
                           label=method if i == 0 else None)
    ax.set_ylabel(panels[what] + " error (mm)", fontsize=9)
    ax.legend(fontsize=8)
axes[-1].set_xticks([i + 0.4 for i in range(len(cases))])
axes[-1].set_xticklabels(cases, rotation=60, ha="right", fontsize=7)
axes[0].set_title("validation suite: error before and after each method, per case")
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
