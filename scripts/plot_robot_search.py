#!/usr/bin/python3
"""Trade-off figure of a robot_table3 output directory.

usage: plot_robot_search.py DIR [--dem-sweep SWEEP.csv]
Reads DIR/search.csv and writes DIR/tradeoff.png: efficiency and jump distance against kick-off angle (fixed vs
variable friction, one line per spring), and where the energy goes: work lost to the bed's normal resistance (the
inertial, added-mass-like part) against work lost to friction and the effective friction, as the angle varies.
With --dem-sweep, the DEM's added mass and steady mu_eff per angle (a dem_sweep's sweep.csv) are drawn as well.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(argv):
    if len(argv) < 2:
        print(__doc__)
        return 2
    out = argv[1]
    dem = argv[argv.index("--dem-sweep") + 1] if "--dem-sweep" in argv else None
    rows = list(csv.DictReader(open(out + "/search.csv")))
    for r in rows:
        for k in r:
            if k != "friction":
                r[k] = float(r[k])
    springs = sorted({r["spring_stiffness_Nm_per_rad"] for r in rows})
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    styles = {"fixed": "-", "variable": "--"}
    for f in ("fixed", "variable"):
        for i, k in enumerate(springs):
            sel = sorted((r for r in rows if r["friction"] == f and r["spring_stiffness_Nm_per_rad"] == k),
                         key=lambda r: r["angle_deg"])
            a = [r["angle_deg"] for r in sel]
            color = "C%d" % i
            ax[0].plot(a, [r["efficiency"] for r in sel], styles[f], color=color,
                       label="%s mu, k %.0f N m/rad" % (f, k))
            ax[1].plot(a, [r["landing_x_m"] for r in sel], styles[f], color=color)
        # Energy split for the default-like (second) spring.
        k = springs[min(1, len(springs) - 1)]
        sel = sorted((r for r in rows if r["friction"] == f and r["spring_stiffness_Nm_per_rad"] == k),
                     key=lambda r: r["angle_deg"])
        a = [r["angle_deg"] for r in sel]
        used = [max(r["energy_used_J"], 1e-12) for r in sel]
        ax[2].plot(a, [-r["normal_work_J"] / u for r, u in zip(sel, used)], styles[f], color="C0",
                   label="lost to normal resistance (%s mu)" % f)
        ax[2].plot(a, [-r["friction_work_J"] / u for r, u in zip(sel, used)], styles[f], color="C3",
                   label="lost to friction (%s mu)" % f)
        ax[2].plot(a, [r["mean_mu_eff"] for r in sel], styles[f], color="C2", label="mean mu_eff (%s)" % f)
    if dem:
        d = list(csv.DictReader(open(dem)))
        da = [float(r["angle_deg"]) for r in d]
        ax2 = ax[2].twinx()
        ax2.plot(da, [float(r["added_mass_kg"]) for r in d], "ks-", label="DEM added mass [kg]")
        ax[2].plot(da, [float(r["mu_eff_steady"]) for r in d], "g^", label="DEM steady mu_eff")
        ax2.set_ylabel("DEM added mass [kg]")
        ax2.legend(loc="upper center", fontsize=7)
    ax[0].set_ylabel("hopping efficiency [-]")
    ax[1].set_ylabel("jump distance to touch-down [m]")
    ax[2].set_ylabel("fraction of the energy used / mu [-]")
    for x in ax:
        x.set_xlabel("kick-off angle from the horizontal [deg]")
        x.grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    ax[2].legend(fontsize=7, loc="upper left")
    ax[0].set_title("efficiency (solid: fixed mu, dashed: mu(theta))")
    ax[1].set_title("jump distance")
    ax[2].set_title("trade-off: bed resistance vs friction")
    fig.tight_layout()
    fig.savefig(out + "/tradeoff.png", dpi=110)
    print("wrote %s/tradeoff.png" % out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
