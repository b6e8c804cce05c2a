#!/usr/bin/env python3
"""Plots a calibration fit (docs/calibration.md, "Plots").

    flatfloor-calib LOG... -o result.json --plots DIR
    python3 tools/plot_calib.py DIR [--out OUTDIR]

Reads the CSV files flatfloor-calib wrote into DIR and writes, into OUTDIR (default DIR):
  run_<k>.png   per run, the report's Figures 4-7 and 4-8 done properly: the gyro and both
                accelerometers, measured (bin means) against modelled, the still / firing /
                coasting segments shaded, time from the first firing's start; the normalized
                residuals; the navigation (heading, or the along-axis position) against the model.
  thrust.png    the fitted thrust profile: full thrust until drop_after, then drop_factor of it,
                with 1-sigma bands.
"""

import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SHADE = {"firing": ("tab:orange", 0.25), "coasting": ("tab:blue", 0.12)}
CHANNELS = [("gyro", "gyro [rad/s]"), ("accel_x", "accel x [m/s$^2$]"), ("accel_y", "accel y [m/s$^2$]")]


def read_rows(path):
    try:
        with open(path, newline="") as f:
            return list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"plot_calib: {path}: {e.strerror}; expected the files of flatfloor-calib --plots")


def number(text):
    return float(text) if text not in ("", "nan") else math.nan


def shade(ax, segments, origin):
    for s in segments:
        if s["kind"] in SHADE:
            colour, alpha = SHADE[s["kind"]]
            ax.axvspan(number(s["begin"]) - origin, number(s["end"]) - origin, color=colour, alpha=alpha, lw=0)


def plot_run(directory, out, run, segments):
    k = run["index"]
    bins = read_rows(os.path.join(directory, f"run_{k}_bins.csv"))
    fixes = read_rows(os.path.join(directory, f"run_{k}_fixes.csv"))
    firing = [s for s in segments if s["kind"] == "firing"]
    origin = number(firing[0]["begin"]) if firing else 0.0
    t = [(number(b["begin"]) + number(b["end"])) / 2 - origin for b in bins]

    fig, axes = plt.subplots(5, 1, figsize=(9, 12), sharex=True)
    for ax, (name, label) in zip(axes, CHANNELS):
        shade(ax, segments, origin)
        ax.plot(t, [number(b[f"{name}_measured"]) for b in bins], ".", ms=3, color="0.35", label="measured")
        ax.plot(t, [number(b[f"{name}_model"]) for b in bins], "-", lw=1.2, color="tab:red", label="model")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)

    ax = axes[3]
    shade(ax, segments, origin)
    for (name, _), colour in zip(CHANNELS, ("tab:green", "tab:purple", "tab:brown")):
        ax.plot(t, [number(b[f"{name}_residual"]) for b in bins], ".", ms=3, color=colour, label=name)
    ax.axhline(2, color="0.5", lw=0.8, ls="--")
    ax.axhline(-2, color="0.5", lw=0.8, ls="--")
    ax.set_ylabel("residual [sigma]")
    ax.legend(loc="upper right", fontsize=8, ncol=3)
    ax.grid(alpha=0.3)

    ax = axes[4]
    shade(ax, segments, origin)
    tf = [number(f["t"]) - origin for f in fixes]
    rotation = run["kind"] == "rotation"
    column = "heading" if rotation else "along"
    ax.plot(tf, [number(f[column]) for f in fixes], ".", ms=3, color="0.35", label="navigation")
    ax.plot(tf, [number(f[f"{column}_model"]) for f in fixes], "-", lw=1.2, color="tab:red", label="model")
    ax.set_ylabel("heading [rad]" if rotation else "along axis [m]")
    ax.set_xlabel("time from the firing's start [s]")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)

    heading = number(run["heading"])
    fig.suptitle(f"{run['name']}: {run['kind']}, heading {math.degrees(heading):.1f} deg "
                 "(orange: firing, blue: coasting)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, f"run_{k}.png"), dpi=110)
    plt.close(fig)


def plot_thrust(directory, out):
    p = {r["name"]: r for r in read_rows(os.path.join(directory, "parameters.csv"))}
    after, factor = number(p["drop_after"]["value"]), number(p["drop_factor"]["value"])
    s_after, s_factor = number(p["drop_after"]["sigma"]), number(p["drop_factor"]["sigma"])
    fig, ax = plt.subplots(figsize=(7, 4))
    if math.isnan(after):
        end = 3.0
        ax.plot([0, end], [1, 1], color="tab:red")
        ax.set_title("thrust profile: no drop fitted")
    else:
        end = max(3.0, after + 2.0)
        ax.step([0, after, end], [1, factor, factor], where="post", color="tab:red", label="fitted")
        if not math.isnan(s_factor):
            ax.fill_between([after, end], factor - s_factor, factor + s_factor, color="tab:red", alpha=0.2,
                            label="1 sigma")
        if not math.isnan(s_after):
            ax.axvspan(after - s_after, after + s_after, color="tab:red", alpha=0.2)
        ax.set_title(f"thrust drop after {after:.3f} +/- {s_after:.3f} s to {factor:.3f} +/- {s_factor:.3f}")
        ax.legend(loc="upper right")
    ax.set_xlim(0, end)
    ax.set_ylim(0, 1.1)
    ax.set_xlabel("time since the thrusters began firing [s]")
    ax.set_ylabel("thrust / full thrust")
    ax.grid(alpha=0.3)
    lines = []
    for name, unit in (("thrust_x", "m/s$^2$"), ("thrust_y", "m/s$^2$"), ("thrust_turn", "rad/s$^2$")):
        v, s = number(p[name]["value"]), number(p[name]["sigma"])
        if not math.isnan(v):
            lines.append(f"{name} {v:.5g} +/- {s:.2g} {unit} per thruster")
    if lines:
        ax.text(0.02, 0.05, "\n".join(lines), transform=ax.transAxes, fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "thrust.png"), dpi=110)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description="Plots flatfloor-calib --plots DIR")
    parser.add_argument("dir", help="the folder flatfloor-calib --plots wrote")
    parser.add_argument("--out", help="where to write the PNG files (default: DIR)")
    args = parser.parse_args()
    out = args.out or args.dir
    os.makedirs(out, exist_ok=True)
    runs = read_rows(os.path.join(args.dir, "runs.csv"))
    segments = read_rows(os.path.join(args.dir, "segments.csv"))
    written = 0
    for run in runs:
        if run["used"] != "1":
            continue
        plot_run(args.dir, out, run, [s for s in segments if s["index"] == run["index"]])
        written += 1
    plot_thrust(args.dir, out)
    print(f"plot_calib: {written} run plots and thrust.png in {out}")


if __name__ == "__main__":
    main()
