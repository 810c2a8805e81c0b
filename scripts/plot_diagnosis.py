#!/usr/bin/python3
"""Figures of a diagnosis (hop_diagnose writes the data, this draws it).

usage: plot_diagnosis.py DIR     (reads DIR/diagnosis.json and DIR/series_*.csv, writes DIR/residuals.png,
                                  DIR/term.png, DIR/heldout.png and, for robot hops, DIR/trajectory.png)
"""
import csv
import glob
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MODELS = ["recorded", "baseline", "recalibrated", "final", "heldout_recalibrated", "heldout_final"]
UNITS = {"depth": ("mm", 1e3), "slip": ("mm", 1e3), "terrain_normal": ("N", 1.0), "terrain_tangential": ("N", 1.0),
         "body_x": ("mm", 1e3), "body_z": ("mm", 1e3), "body_pitch": ("deg", 180.0 / math.pi),
         "foot_slip": ("mm", 1e3), "foot_sinkage": ("mm", 1e3), "foot_normal": ("N", 1.0),
         "foot_tangential": ("N", 1.0), "foot_moment": ("N m", 1.0)}


def read_series(path):
    with open(path) as f:
        title = f.readline().lstrip("# ").strip()
        rows = list(csv.DictReader(f))
    channels = []
    for key in rows[0].keys():
        if key.endswith("_recorded"):
            channels.append(key[: -len("_recorded")])
    data = {"t": [float(r["t"]) for r in rows], "title": title, "channels": channels}
    for c in channels:
        for m in MODELS:
            data[c + "_" + m] = [float(r[c + "_" + m]) for r in rows]
    return data


def short(path):
    """The last two components of a bag's path: trials of different sweeps often share a file name."""
    parts = path.strip().split("/")
    return "/".join(parts[-2:])


def residual(s, channel, model):
    return [a - b for a, b in zip(s[channel + "_recorded"], s[channel + "_" + model])]


def main(d):
    with open(os.path.join(d, "diagnosis.json")) as f:
        diag = json.load(f)
    paths = sorted(glob.glob(os.path.join(d, "series_*.csv")), key=lambda p: int(p.split("_")[-1].split(".")[0]))
    if not paths:
        sys.exit("plot_diagnosis: no series_*.csv in " + d)
    series = [read_series(p) for p in paths]
    channels = max((s["channels"] for s in series), key=len)
    mm = diag["mismatch"]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]

    # Residual per channel over time, before (model as given) and after (final model), the located window marked.
    fig, axes = plt.subplots(len(channels), 1, figsize=(9, 2.6 * len(channels)), sharex=True, squeeze=False)
    for ax, c in zip(axes[:, 0], channels):
        unit, k = UNITS.get(c, ("", 1.0))
        for i, s in enumerate(series):
            if c not in s["channels"]:
                continue
            col = colors[i % len(colors)]
            ax.plot(s["t"], [k * r for r in residual(s, c, "baseline")], "--", color=col, lw=0.8, alpha=0.7)
            ax.plot(s["t"], [k * r for r in residual(s, c, "final")], "-", color=col, lw=1.0,
                    label=short(s["title"].split(",")[0]))
        if c == mm["channel"]:
            ax.axvspan(mm["t_start"], mm["t_end"], color="orange", alpha=0.2, label="located window")
        ax.set_ylabel("%s residual [%s]" % (c, unit))
        ax.axhline(0.0, color="k", lw=0.5)
    hops = any(t.get("kind") == "hop" for t in diag["trials"])
    axes[-1, 0].set_xlabel("time since the release [s]" if hops else "time since the drive's onset [s]")
    axes[0, 0].set_title("recorded - simulated: dashed as given, solid %s (verdict %s)" %
                         ("with the terms found" if diag["missing_physics"] else "recalibrated", diag["verdict"]))
    axes[0, 0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "residuals.png"), dpi=110)
    plt.close(fig)

    # The located channel in every trial: data, the model without the term (recalibrated) and with it.
    c = mm["channel"] if mm["channel"] in channels else channels[0]
    unit, k = UNITS.get(c, ("", 1.0))
    n = len(series)
    cols = min(n, 3)
    rows = int(math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False)
    for i, s in enumerate(series):
        ax = axes[i // cols][i % cols]
        if c in s["channels"]:
            ax.plot(s["t"], [k * v for v in s[c + "_recorded"]], ".", color="0.5", ms=2, label="recorded")
            ax.plot(s["t"], [k * v for v in s[c + "_recalibrated"]], "-", color="tab:blue", label="recalibrated")
            if diag["missing_physics"]:
                ax.plot(s["t"], [k * v for v in s[c + "_final"]], "-", color="tab:red",
                        label="+ " + ", ".join(t["term"] for t in diag["missing_physics"]))
        ax.set_title(short(s["title"]), fontsize=8)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("%s [%s]" % (c, unit))
    for j in range(n, rows * cols):
        axes[j // cols][j % cols].axis("off")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "term.png"), dpi=110)
    plt.close(fig)

    # Held out: each trial predicted by the fit to the others, NRMSE over its channels (scaled by their range).
    rng = {}
    for c2 in channels:
        vals = [v for s in series if c2 in s["channels"] for v in s[c2 + "_recorded"]]
        rng[c2] = max(max(vals) - min(vals), 1e-300)

    def nrmse(s, model):
        sq, cnt = 0.0, 0
        for c2 in s["channels"]:
            for r in residual(s, c2, model):
                sq += (r / rng[c2]) ** 2
                cnt += 1
        return math.sqrt(sq / cnt)

    fig, ax = plt.subplots(figsize=(max(6, 1.0 * n + 2), 3.8))
    xs = range(n)
    ax.bar([x - 0.2 for x in xs], [nrmse(s, "heldout_recalibrated") for s in series], 0.4, label="recalibrated")
    ax.bar([x + 0.2 for x in xs], [nrmse(s, "heldout_final") for s in series], 0.4,
           label="with the terms found" if diag["missing_physics"] else "final (= recalibrated)")
    ax.set_xticks(list(xs))
    ax.set_xticklabels([short(s["title"].split(",")[0]).replace(".bag", "") for s in series],
                       rotation=30, ha="right", fontsize=7)
    ax.set_ylabel("held-out NRMSE")
    ax.set_title("each trial predicted by the model fitted to the others")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "heldout.png"), dpi=110)
    plt.close(fig)
    wrote = "residuals.png, term.png, heldout.png"

    # A hop's path: the body's height over its travel, recorded and re-simulated before (as given) and after.
    if hops and all("body_x" in s["channels"] and "body_z" in s["channels"] for s in series):
        fig, ax = plt.subplots(figsize=(9, 4.5))
        for i, s in enumerate(series):
            col = colors[i % len(colors)]
            ax.plot([1e3 * v for v in s["body_x_recorded"]], [1e3 * v for v in s["body_z_recorded"]], ".", color=col,
                    ms=1.5, alpha=0.6)
            ax.plot([1e3 * v for v in s["body_x_baseline"]], [1e3 * v for v in s["body_z_baseline"]], "--", color=col,
                    lw=0.8)
            ax.plot([1e3 * v for v in s["body_x_final"]], [1e3 * v for v in s["body_z_final"]], "-", color=col, lw=1.0,
                    label=short(s["title"].split(",")[0]))
        ax.set_xlabel("body x from the release [mm]")
        ax.set_ylabel("body height [mm]")
        ax.set_title("hops: recorded (dots), as given (dashed), %s (solid)" %
                     ("with the terms found" if diag["missing_physics"] else "recalibrated"))
        ax.legend(fontsize=7, ncol=2)
        fig.tight_layout()
        fig.savefig(os.path.join(d, "trajectory.png"), dpi=110)
        plt.close(fig)
        wrote += ", trajectory.png"
    print("plot_diagnosis: wrote " + wrote + " in " + d)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
