#!/usr/bin/python3
"""Figures of a dem_sweep output directory, like the paper's Fig. 6, 7, 8, 9 and 10.

usage: plot_dem_sweep.py DIR     (reads DIR/trial_*.csv and DIR/field_*.csv, writes DIR/fig*.png)
"""
import csv
import glob
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402


def read_csv(path):
    with open(path) as f:
        rows = [line for line in f if not line.startswith("#")]
    reader = csv.DictReader(rows)
    out = {k: [] for k in reader.fieldnames}
    for row in reader:
        for k, v in row.items():
            try:
                out[k].append(float(v))
            except ValueError:
                out[k].append(v)
    return out


def header_value(path, key):
    with open(path) as f:
        first = f.readline()
    m = re.search(key + r"=([-0-9.eE+]+)", first)
    return float(m.group(1)) if m else 0.0


def angle_of(path):
    return float(re.search(r"trial_([0-9.]+)\.csv", path).group(1))


def time_series(d, trials):
    figs = [("fig6_depth.png", "s_axis", 1e3, "intrusion depth along the force axis [mm]"),
            ("fig7_speed.png", "v_axis", 1.0, "intrusion speed along the force axis [m/s]")]
    for name, key, scale, label in figs:
        plt.figure(figsize=(6, 4))
        for angle, t in trials:
            plt.plot([x * 1e3 for x in t["t"]], [v * scale for v in t[key]], label="%g deg" % angle)
        plt.xlabel("time [ms]")
        plt.ylabel(label)
        plt.grid(alpha=0.3)
        plt.legend()
        plt.tight_layout()
        plt.savefig(os.path.join(d, name), dpi=120)
        plt.close()
    plt.figure(figsize=(6, 4))
    for angle, t in trials:
        n_max = max(t["N_bottom"]) or 1.0
        ts, mus, totals = [], [], []
        fy = t.get("F_total_y", [0.0] * len(t["t"]))  # older outputs lack it
        for x, n, f, drive, fx, fyy, fz in zip(t["t"], t["N_bottom"], t["F_friction"], t["F_drive"], t["F_total_x"],
                                              fy, t["F_total_z"]):
            if n > 0.05 * n_max and drive > 0.0:  # eq. 3 is noise while the bottom is unloaded
                ts.append(x * 1e3)
                mus.append(f / n)
                totals.append(math.hypot(fx, fyy) / fz if fz > 0.0 else float("nan"))
        line, = plt.plot(ts, mus, label="%g deg, bottom face" % angle)
        plt.plot(ts, totals, "--", color=line.get_color(), label="%g deg, whole plate" % angle)
    plt.xlabel("time [ms]")
    plt.ylabel("effective friction, tangential / normal [-]")
    plt.title("bottom face: F_friction / N_bottom; whole plate: |F_xy| / F_z", fontsize=9)
    plt.grid(alpha=0.3)
    plt.legend(fontsize=8)
    plt.tight_layout()
    plt.savefig(os.path.join(d, "fig10_mu_eff.png"), dpi=120)
    plt.close()


def plate_outline(x0, z0, length=0.15, thickness=0.01):
    return [(x0 - length / 2, z0), (x0 + length / 2, z0), (x0 + length / 2, z0 + thickness),
            (x0 - length / 2, z0 + thickness)]


def fields(d):
    files = sorted(glob.glob(os.path.join(d, "field_*_t*ms.csv")))
    by_time = {}
    for f in files:
        m = re.search(r"field_([0-9.]+)_t([0-9]+)ms\.csv", f)
        by_time.setdefault(m.group(2), []).append((float(m.group(1)), f))
    for t_ms, items in by_time.items():
        items.sort(reverse=True)
        for fig_name, cols in [("fig8_v_norm_t%sms.png" % t_ms, ["v_norm"]),
                               ("fig9_components_t%sms.png" % t_ms, ["v_norm_vertical", "v_norm_horizontal"])]:
            fig, axes = plt.subplots(len(cols), len(items), figsize=(4.2 * len(items), 3.2 * len(cols)),
                                     squeeze=False)
            for c, col in enumerate(cols):
                for k, (angle, f) in enumerate(items):
                    g = read_csv(f)
                    ax = axes[c][k]
                    vals = [v if not math.isnan(v) else 0.0 for v in g[col]]
                    sizes = [max(1.0, (r * 1e3) ** 2 * 0.6) for r in g["radius"]]
                    sc = ax.scatter([x * 1e3 for x in g["x"]], [z * 1e3 for z in g["z"]], c=vals, s=sizes,
                                    cmap="jet", vmin=-0.5 if col != "v_norm" else 0.0, vmax=1.0, linewidths=0)
                    px, pz = header_value(f, "x"), header_value(f, "z")
                    ax.add_patch(Polygon([(a * 1e3, b * 1e3) for a, b in plate_outline(px, pz)], closed=True,
                                         fc="0.3", ec="k"))
                    ax.set_aspect("equal")
                    ax.set_title("%g deg, %s, t = %s ms" % (angle, col, t_ms), fontsize=9)
                    ax.set_xlabel("x [mm]")
                    ax.set_ylabel("z [mm]")
                    fig.colorbar(sc, ax=ax, shrink=0.8)
            fig.tight_layout()
            fig.savefig(os.path.join(d, fig_name), dpi=110)
            plt.close(fig)


def main(d):
    trials = sorted(((angle_of(p), read_csv(p)) for p in glob.glob(os.path.join(d, "trial_*.csv"))), reverse=True)
    if not trials:
        sys.exit("plot_dem_sweep: no trial_*.csv in " + d)
    time_series(d, trials)
    fields(d)
    print("plot_dem_sweep: wrote " + ", ".join(sorted(os.path.basename(p) for p in glob.glob(os.path.join(d, "fig*.png")))))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
