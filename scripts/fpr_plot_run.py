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
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fpr_plot_common import InputError, need_columns, read_csv, read_json_object, run_main  # noqa: E402
import fpr_plot_common  # noqa: E402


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
    fpr_plot_common.save_figure(fig, os.path.join(out, name), plt)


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
    run_main("fpr_plot_run", plot, sys.argv[1], sys.argv[2])


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def plot(run, out):
    os.makedirs(out, exist_ok=True)
    log = read_csv(os.path.join(run, "log.csv"), need_rows=True)
    quads_path = os.path.join(run, "quadrotors.csv")
    quads = read_csv(quads_path, need_rows=True)
    need_columns(quads_path, quads, ["quad", "t"] + ["att_" + c for c in ("qw", "qx", "qy", "qz")] +
                 ["att_d_" + c for c in ("qw", "qx", "qy", "qz")])
    if any(math.isnan(v) or v != int(v) or v < 0 for v in quads["quad"]):
        raise InputError(f"{quads_path}: column 'quad' must hold drone numbers (0, 1, ...)")
    drones = per_drone(quads)
    metrics_path = os.path.join(run, "metrics.json")
    metrics = read_json_object(metrics_path)
    # The keys the figures use, checked here so that a wrong kind is named.
    for key in ("force_true_n", "force_desired_n"):
        if key in metrics and not is_number(metrics[key]):
            raise InputError(f"{metrics_path}: key '{key}' must be a number, not {metrics[key]!r:.40}")
    target = metrics.get("target")
    if target is not None and not (isinstance(target, list) and len(target) == 3 and all(map(is_number, target))):
        raise InputError(f"{metrics_path}: key 'target' must be [x, y, z] in m, not {target!r:.40}")
    need = ["t", "fz_e", "px", "py", "pz"] + (["qw", "qx", "qy", "qz", "board_fx", "board_fy", "board_fz"]
                                             if "force_desired_n" in metrics else [])
    need_columns(os.path.join(run, "log.csv"), log, need)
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
