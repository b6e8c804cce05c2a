#!/usr/bin/env python3
"""Plots one run from its CSVs (`flatfloor log csv LOG CSV_DIR`, docs/log.md).

Usage: tools/plot_run.py CSV_DIR OUT_DIR

Writes OUT_DIR/path.png, TOM-B's path on the floor with its heading every few seconds, the
commanded path and the floor's outline (the report's Figures 2-7 and 3-9), and
OUT_DIR/history.png, commanded against actual x, y and yaw, the thruster firings (the counter
loads) and the DAC counts over time.

Reads plant.state.csv, mainframe.command.csv, plant.counters.csv and plant.dacs.csv. A missing
stream or column leaves out what needs it, with a warning on stderr. A CSV that is there but
malformed is reported by file and line and left out too, and the exit status is then 1 (2 for a
bad command line). Needs matplotlib (Debian: python3-matplotlib, for /usr/bin/python3).
"""

import argparse
import csv
import math
import os
import re
import sys

try:
    import matplotlib

    matplotlib.use("Agg")  # files only: no display on a test machine or the lab's server
    import matplotlib.pyplot as plt
    import numpy as np
except ImportError as error:
    sys.exit(
        f"plot_run.py: {error} under {sys.executable}; install python3-matplotlib "
        "(Debian) or run the script with /usr/bin/python3"
    )

# The flat floor is 86 x 44 ft (report ch. 1.4.3), its centre the origin of floor coordinates.
FLOOR_X_M = 86 * 0.3048
FLOOR_Y_M = 44 * 0.3048
HEADING_ARROW_M = 0.6
MAX_HEADING_ARROWS = 40

HEADER_CELL = re.compile(r"^(?P<name>[^\[\]]+?)(?: \[(?P<unit>[^\[\]]*)\])?$")

problems = 0  # malformed CSVs seen; any makes the exit status 1


def warn(message):
    print(f"plot_run.py: {message}", file=sys.stderr)


def read_stream(csv_dir, stream):
    """The stream's columns by name (no units) as float arrays, or None if it cannot be used."""
    global problems
    path = os.path.join(csv_dir, stream + ".csv")
    if not os.path.exists(path):
        warn(f"{path}: missing, so what needs stream {stream} is left out")
        return None
    try:
        with open(path, newline="", encoding="ascii") as file:
            rows = csv.reader(file)
            header = next(rows, None)
            if header is None:
                raise ValueError(f"{path}: line 1: empty file, expected the header 't [s],...'")
            names = []
            for cell in header:
                match = HEADER_CELL.match(cell)
                if match is None:
                    raise ValueError(f"{path}: line 1: header cell {cell!r} is not 'name' or 'name [unit]'")
                names.append(match["name"])
            if not names or names[0] != "t":
                raise ValueError(f"{path}: line 1: the first column is {header[:1]}, expected 't [s]'")
            numeric = [i for i, name in enumerate(names) if name != "bytes"]
            columns = [[] for _ in numeric]
            for line, row in enumerate(rows, start=2):
                if len(row) != len(names):
                    raise ValueError(
                        f"{path}: line {line}: {len(row)} cells, expected {len(names)} as in the header"
                    )
                for slot, i in enumerate(numeric):
                    try:
                        columns[slot].append(float(row[i]))
                    except ValueError:
                        raise ValueError(
                            f"{path}: line {line}: column {names[i]!r} is {row[i]!r}, expected a number"
                        ) from None
    except (OSError, UnicodeDecodeError, ValueError) as error:
        warn(f"{error}; stream {stream} is left out")
        problems += 1
        return None
    return {names[i]: np.array(columns[slot]) for slot, i in enumerate(numeric)}


def need(data, stream, columns, what):
    """True if the stream was read and has every column; else a warning that `what` is left out."""
    if data is None:
        return False
    missing = [c for c in columns if c not in data]
    if missing:
        warn(f"stream {stream} has no column {', '.join(missing)}: {what} is left out")
        return False
    return True


def position_commands(command):
    """The command's x, y and yaw where it is a position (mode 1); NaN where it is a rate.

    In rate mode (mode 0) the same words carry velocities (docs/protocol.md), which are not a path.
    """
    if "mode" not in command:
        warn("stream mainframe.command has no column mode: every command is taken as a position")
        return command
    position = command["mode"] == 1
    if len(position) and not position.any():
        warn("stream mainframe.command holds rate commands only (mode 0): no commanded path to show")
    out = dict(command)
    for name in ("x", "y", "yaw"):
        if name in out:
            out[name] = np.where(position, out[name], np.nan)
    return out


def unwrapped(yaw):
    """Yaw without its 2 pi jumps, NaNs kept where they are.

    TOM-B's yaw is continuous and the link's is wrapped to (-pi, pi]: unwrapped, both read as one
    curve. A NaN would spread through np.unwrap's running sum, so only the finite values take part.
    """
    out = np.array(yaw, dtype=float)
    finite = np.isfinite(out)
    if finite.any():
        out[finite] = np.unwrap(out[finite])
    return out


def heading_indices(t):
    """Samples a few seconds apart: a whole number of seconds, at most MAX_HEADING_ARROWS of them."""
    if len(t) == 0:
        return []
    span = t[-1] - t[0]
    step = max(1.0, math.ceil(span / MAX_HEADING_ARROWS)) if span > 0 else 1.0
    chosen, next_t = [], t[0]
    for i, ti in enumerate(t):
        if ti >= next_t:
            chosen.append(i)
            next_t = ti + step
    return chosen


def draw_path(ax, state, command, have_state, have_command, arrow_m):
    if have_command:
        cmd = position_commands(command)
        ax.plot(cmd["x"], cmd["y"], "--x", color="tab:orange", lw=1, ms=6, label="commanded")
    if have_state:
        ax.plot(state["x"], state["y"], color="tab:blue", lw=1, label="TOM-B")
        # As in the report's figures: a dot at the centre of mass, an arrow along the heading.
        idx = heading_indices(state["t"])
        x, y, yaw = state["x"][idx], state["y"][idx], state["yaw"][idx]
        ax.plot(x, y, "o", color="tab:blue", ms=3)
        ax.quiver(
            x, y, arrow_m * np.cos(yaw), arrow_m * np.sin(yaw), angles="xy",
            scale_units="xy", scale=1, color="tab:blue", width=0.003,
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, lw=0.3)


def plot_path(state, command, out_dir):
    have_state = need(state, "plant.state", ["t", "x", "y", "yaw"], "the actual path")
    have_command = need(command, "mainframe.command", ["t", "x", "y"], "the commanded path")
    # A path much smaller than the floor (the hold moves 5 cm) gets a close-up beside the floor.
    extent = 0.0
    if have_state and len(state["x"]) > 0:
        extent = max(np.ptp(state["x"]), np.ptp(state["y"]), 0.01)
    close_up = 0.0 < extent < FLOOR_Y_M / 10
    fig, axes = plt.subplots(1, 2 if close_up else 1, figsize=(16 if close_up else 11, 6.5),
                             squeeze=False, gridspec_kw={"width_ratios": [2, 1]} if close_up else None)
    ax = axes[0][0]
    ax.add_patch(
        plt.Rectangle(
            (-FLOOR_X_M / 2, -FLOOR_Y_M / 2), FLOOR_X_M, FLOOR_Y_M, fill=False, color="0.3", lw=1.5,
            label="floor 86 x 44 ft",
        )
    )
    draw_path(ax, state, command, have_state, have_command, HEADING_ARROW_M)
    margin = 1.0
    ax.set_xlim(-FLOOR_X_M / 2 - margin, FLOOR_X_M / 2 + margin)
    ax.set_ylim(-FLOOR_Y_M / 2 - margin, FLOOR_Y_M / 2 + margin)
    ax.set_title("TOM-B on the flat floor (arrows: heading)")
    ax.legend(loc="upper right", fontsize="small")
    if close_up:
        zoom = axes[0][1]
        draw_path(zoom, state, command, have_state, have_command, 0.3 * extent)
        cx = (np.min(state["x"]) + np.max(state["x"])) / 2
        cy = (np.min(state["y"]) + np.max(state["y"])) / 2
        half = 0.8 * extent
        zoom.set_xlim(cx - half, cx + half)
        zoom.set_ylim(cy - half, cy + half)
        zoom.set_title(f"close-up ({extent * 1000:.0f} mm across)")
    fig.tight_layout()
    path = os.path.join(out_dir, "path.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_history(state, command, counters, dacs, out_dir):
    panels = []
    cmd = position_commands(command) if command is not None else None
    for name, unit in (("x", "m"), ("y", "m"), ("yaw", "rad")):
        actual = need(state, "plant.state", ["t", name], f"the actual {name}")
        commanded = need(command, "mainframe.command", ["t", name], f"the commanded {name}")
        if actual or commanded:
            panels.append(("track", name, unit, actual, commanded))
    # read_stream() made sure of "t"; the other columns are each stream's own.
    channels = []
    if counters is not None:
        channels = sorted((c for c in counters if re.fullmatch(r"ch\d+", c)), key=lambda c: int(c[2:]))
        if channels:
            panels.append(("firings",))
        else:
            warn("stream plant.counters has no column ch1..ch40: the firings panel is left out")
    dac_columns = []
    if dacs is not None:
        dac_columns = [c for c in ("z", "pitch", "roll") if c in dacs]
        if dac_columns:
            panels.append(("dacs",))
        else:
            warn("stream plant.dacs has no column z, pitch or roll: the DAC panel is left out")
    if not panels:
        warn("no stream to plot over time: history.png is not written")
        return None

    fig, axes = plt.subplots(len(panels), 1, figsize=(11, 2.2 * len(panels) + 1), sharex=True, squeeze=False)
    for ax, panel in zip(axes[:, 0], panels):
        if panel[0] == "track":
            _, name, unit, actual, commanded = panel
            shown = unwrapped if name == "yaw" else (lambda values: values)
            if commanded:
                finite = ~np.isnan(cmd[name])
                ax.plot(cmd["t"][finite], shown(cmd[name][finite]), "--", color="tab:orange", lw=1,
                        label="commanded")
            if actual:
                ax.plot(state["t"], shown(state[name]), color="tab:blue", lw=1, label="actual")
            ax.set_ylabel(f"{name} [{unit}]")
            ax.legend(loc="upper right", fontsize="small")
        elif panel[0] == "firings":
            # One row per thruster channel, coloured by the load written to its down counter.
            loads = np.array([counters[c] for c in channels])
            t = counters["t"]
            if len(t) >= 2:
                mesh = ax.pcolormesh(t, np.arange(1, len(channels) + 1), loads, shading="nearest",
                                     cmap="Greys")
                # Inset, so that this panel keeps the width of the others and the time axes align.
                fig.colorbar(mesh, cax=ax.inset_axes([1.005, 0.0, 0.012, 1.0]), label="load [count]")
            ax.set_ylabel("channel")
            ax.set_title("thruster firings (counter loads)", fontsize="small")
        else:
            for c in dac_columns:
                ax.step(dacs["t"], dacs[c], where="post", lw=1, label=c)
            ax.set_ylabel("DAC [count]")
            ax.legend(loc="upper right", fontsize="small")
        ax.grid(True, lw=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    path = os.path.join(out_dir, "history.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main():
    parser = argparse.ArgumentParser(description="Plots a flatfloor run from its CSVs (docs/log.md).")
    parser.add_argument("csv_dir", help="the CSVs of one run (flatfloor log csv LOG CSV_DIR)")
    parser.add_argument("out_dir", help="where path.png and history.png go (created if missing)")
    args = parser.parse_args()
    if not os.path.isdir(args.csv_dir):
        parser.error(f"{args.csv_dir}: not a directory")
    try:
        os.makedirs(args.out_dir, exist_ok=True)
    except OSError as error:
        parser.error(f"{args.out_dir}: cannot create: {error.strerror}")

    state = read_stream(args.csv_dir, "plant.state")
    command = read_stream(args.csv_dir, "mainframe.command")
    counters = read_stream(args.csv_dir, "plant.counters")
    dacs = read_stream(args.csv_dir, "plant.dacs")
    written = [
        plot_path(state, command, args.out_dir),
        plot_history(state, command, counters, dacs, args.out_dir),
    ]
    for path in written:
        if path is not None:
            print(path)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
