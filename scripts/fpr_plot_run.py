#!/usr/bin/python3
"""Plots of one fpr-sim run (called by fpr-report; needs Debian's python3-matplotlib).

Usage: fpr_plot_run.py RUN_DIR OUT_DIR

Reads RUN_DIR/log.csv, quadrotors.csv and metrics.json (columns by name) and
writes, as the paper's figures:
  relative_pose.png   X_PB of each drone: raw vision, filtered, truth (Fig. 6)
  force_z.png         the observer's vertical force estimate (Fig. 8)
  attitude.png        each drone's attitude setpoint and attitude in O_i (Fig. 9)
  position_error.png  the platform's distance to the target (Fig. 7 / 10)
  contact_force.png   the normal force on the board against the desired (Fig. 11)
Figures whose data the run does not have are skipped.
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


class InputError(Exception):
    """A problem with the run's files, said so a user can act on it."""


def read_csv(path, need_rows=False):
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
    except FileNotFoundError:
        raise InputError(f"{path}: no such file")
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text CSV (not UTF-8)")
    except csv.Error as e:
        raise InputError(f"{path}: not a CSV ({e})")
    if not rows:
        if need_rows:
            raise InputError(f"{path}: no rows (the run was cut short, or the file is not fpr-sim's)")
        return {}
    columns = {}
    for k in rows[0]:
        values = []
        for line, r in enumerate(rows, start=2):
            v = r.get(k)
            if v is None or v == "":
                values.append(math.nan)
                continue
            try:
                values.append(float(v))
            except ValueError:
                raise InputError(f"{path}:{line}: column '{k}': '{v}' is not a number")
        columns[k] = values
    return columns


def rpy(qw, qx, qy, qz):
    """ZYX roll, pitch, yaw in degrees (eq. 24's convention)."""
    roll = math.atan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (qw * qy - qz * qx))))
    yaw = math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    return [math.degrees(a) for a in (roll, pitch, yaw)]


def per_drone(q):
    drones = sorted(set(int(d) for d in q["quad"]))
    out = {}
    for d in drones:
        idx = [k for k, v in enumerate(q["quad"]) if int(v) == d]
        out[d] = {key: [vals[k] for k in idx] for key, vals in q.items()}
    return out


def unwrap_deg(series):
    """Angles in degrees made continuous (a yaw near 180 degrees would jump by 360)."""
    out, offset = [], 0.0
    for k, v in enumerate(series):
        if k > 0 and not math.isnan(v) and not math.isnan(series[k - 1]):
            step = v - series[k - 1]
            offset -= 360.0 * round(step / 360.0)
        out.append(v + offset)
    return out


def unwrap_against(series, reference):
    """Each angle moved by the multiple of 360 degrees that brings it nearest the reference at the same
    sample, so that an estimate and its truth near +-180 degrees are drawn on the same side."""
    return [v if math.isnan(v) or math.isnan(r) else v + 360.0 * round((r - v) / 360.0)
            for v, r in zip(series, reference)]


def pose_series(d, prefix, reference=None):
    """Position and roll/pitch/yaw series; the angles unwrapped, or against a reference's angles."""
    p = [d[prefix + c] for c in ("px", "py", "pz")]
    angles = [list(a) for a in zip(*(rpy(*quat) for quat in zip(*(d[prefix + c] for c in ("qw", "qx", "qy", "qz")))))]
    if reference is None:
        return p + [unwrap_deg(a) for a in angles]
    return p + [unwrap_against(a, r) for a, r in zip(angles, reference[3:])]


def save_figure(fig, out, name):
    fig.tight_layout()
    fig.savefig(os.path.join(out, name), dpi=90)
    plt.close(fig)


def plot_relative_pose(drones, out):
    if "pb_px" not in next(iter(drones.values())):
        return False
    names = ["x (m)", "y (m)", "z (m)", "roll (deg)", "pitch (deg)", "yaw (deg)"]
    fig, axes = plt.subplots(6, len(drones), figsize=(4.5 * len(drones), 12), sharex=True, squeeze=False)
    for col, (i, d) in enumerate(sorted(drones.items())):
        truth = pose_series(d, "pb_")
        est, raw = pose_series(d, "pb_est_", truth), pose_series(d, "pb_raw_", truth)
        has = [k for k, v in enumerate(d["has_raw"]) if v > 0.5]
        for row in range(6):
            ax = axes[row][col]
            if has:
                ax.plot([d["t"][k] for k in has], [raw[row][k] for k in has], ".", ms=2, color="0.6", label="raw")
            ax.plot(d["t"], est[row], lw=1, label="filtered")
            ax.plot(d["t"], truth[row], lw=1, ls="--", color="k", label="truth")
            if col == 0:
                ax.set_ylabel(names[row])
        axes[0][col].set_title(f"drone {i}: X_PB")
        axes[-1][col].set_xlabel("t (s)")
    axes[0][0].legend(loc="best", fontsize=8)
    save_figure(fig, out, "relative_pose.png")
    return True


def time_plot(out, name, t, series, ylabel, reference=None):
    """One curve (or more) against time, an optional dashed reference line."""
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for values, label in series:
        ax.plot(t, values, lw=1, label=label)
    if reference is not None:
        ax.axhline(reference[0], ls="--", color="k", label=reference[1])
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.legend(loc="best", fontsize=8)
    save_figure(fig, out, name)


def plot_force_z(log, metrics, out):
    weight = (metrics["force_true_n"], "the load's weight") if "force_true_n" in metrics else None
    time_plot(out, "force_z.png", log["t"], [(log["fz_e"], "estimate (agent 0's observer)")],
              "f_z on the platform (N)", weight)


def plot_attitude(drones, out):
    fig, axes = plt.subplots(3, len(drones), figsize=(4.5 * len(drones), 7), sharex=True, squeeze=False)
    for col, (i, d) in enumerate(sorted(drones.items())):
        actual = [unwrap_deg(list(a)) for a in zip(*(rpy(*q) for q in zip(*(d["att_" + c] for c in ("qw", "qx", "qy", "qz")))))]
        setpoint = [unwrap_against(list(a), r) for a, r in
                    zip(zip(*(rpy(*q) for q in zip(*(d["att_d_" + c] for c in ("qw", "qx", "qy", "qz"))))), actual)]
        for row, name in enumerate(("roll", "pitch", "yaw")):
            ax = axes[row][col]
            ax.plot(d["t"], setpoint[row], lw=1, label="setpoint")
            ax.plot(d["t"], actual[row], lw=1, ls="--", label="attitude")
            if col == 0:
                ax.set_ylabel(name + " (deg)")
        axes[0][col].set_title(f"drone {i}, in its frame O_i")
        axes[-1][col].set_xlabel("t (s)")
    axes[0][0].legend(loc="best", fontsize=8)
    save_figure(fig, out, "attitude.png")


def plot_target(log, metrics, scenario_target, out):
    if scenario_target is None:
        return False
    tx, ty, tz = scenario_target
    err = [math.dist((x, y, z), (tx, ty, tz)) for x, y, z in zip(log["px"], log["py"], log["pz"])]
    criterion = (0.15, "success criterion (15 cm)") if "success" in metrics else None
    time_plot(out, "position_error.png", log["t"], [(err, "platform to target")], "distance (m)", criterion)
    return True


def plot_contact(log, metrics, out):
    if "force_desired_n" not in metrics:
        return False
    normal = []
    for k in range(len(log["t"])):
        qw, qx, qy, qz = (log[c][k] for c in ("qw", "qx", "qy", "qz"))
        z_p = (2 * (qx * qz + qw * qy), 2 * (qy * qz - qw * qx), 1 - 2 * (qx * qx + qy * qy))
        normal.append(-sum(a * b for a, b in zip(z_p, (log["board_fx"][k], log["board_fy"][k], log["board_fz"][k]))))
    time_plot(out, "contact_force.png", log["t"], [(normal, "normal force on the board (MuJoCo)")], "force (N)",
              (metrics["force_desired_n"], "desired"))
    return True


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    run, out = sys.argv[1], sys.argv[2]
    # Python's own exceptions (KeyError 't', TypeError, UnicodeDecodeError)
    # told a user nothing: each becomes one line naming the file or key.
    try:
        plot(run, out)
    except InputError as e:
        print(f"fpr_plot_run: {e}", file=sys.stderr)
        sys.exit(2)
    except KeyError as e:
        print(f"fpr_plot_run: {run}: a column or key the plots need is missing: {e}", file=sys.stderr)
        sys.exit(2)
    except (TypeError, ValueError) as e:
        print(f"fpr_plot_run: {run}: a value of the wrong type in its files: {e}", file=sys.stderr)
        sys.exit(2)
    except OSError as e:
        print(f"fpr_plot_run: {e.filename or out}: {e.strerror}", file=sys.stderr)
        sys.exit(2)


def plot(run, out):
    os.makedirs(out, exist_ok=True)
    log = read_csv(os.path.join(run, "log.csv"), need_rows=True)
    drones = per_drone(read_csv(os.path.join(run, "quadrotors.csv")))
    metrics_path = os.path.join(run, "metrics.json")
    try:
        with open(metrics_path, encoding="utf-8") as f:
            metrics = json.load(f)
    except (ValueError, UnicodeDecodeError) as e:
        raise InputError(f"{metrics_path}: not JSON ({e})")
    if not isinstance(metrics, dict):
        raise InputError(f"{metrics_path}: not a JSON object")
    target = metrics.get("target")
    written = []
    if plot_relative_pose(drones, out):
        written.append("relative_pose.png")
    plot_force_z(log, metrics, out)
    written.append("force_z.png")
    plot_attitude(drones, out)
    written.append("attitude.png")
    if plot_target(log, metrics, target, out):
        written.append("position_error.png")
    if plot_contact(log, metrics, out):
        written.append("contact_force.png")
    print(" ".join(written))


if __name__ == "__main__":
    main()
