#!/usr/bin/python3
"""Plots of an fpr-study folder (fpr-study merge runs it): results.csv to PNGs.

budget: per scenario, what each imperfection adds alone over the ideal run
(paired by seed) to the platform's roll, pitch and legs RMSE and to the raw
relative position error: budget_<scenario>.png.
sweep: success rate and errors against the swept value: sweep.png.

Usage: fpr_plot_study.py DIR
"""
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fpr_plot_common import InputError, json_value, need_columns, read_csv, read_json_object, run_main  # noqa: E402
import fpr_plot_common  # noqa: E402


def number(text):
    try:
        return float(text)
    except ValueError:
        return math.nan


def read_rows(path):
    """results.csv's done rows, as dicts of strings (fpr-study merge writes it)."""
    columns = read_csv(path, numeric=False)
    need_columns(path, columns, ["id", "scenario", "seed", "pipeline", "set", "value", "status"])
    n = len(columns["id"])
    rows = [{k: v[i] for k, v in columns.items()} for i in range(n)]
    return [r for r in rows if r["status"] == "done"]


def strings(path, study, key):
    """A list of names from study.json, checked."""
    values = json_value(path, study, key, list)
    if not all(isinstance(v, str) for v in values):
        raise InputError(f"{path}: key '{key}' must be a list of names")
    return values


def main(folder):
    study_path = os.path.join(folder, "study.json")
    study = read_json_object(study_path)
    design = json_value(study_path, study, "design", str)
    rows = read_rows(os.path.join(folder, "results.csv"))
    written = []
    if design == "budget":
        keys = strings(study_path, study, "imperfections")
        for scenario in strings(study_path, study, "scenarios"):
            runs = [r for r in rows if r["scenario"] == scenario and r["pipeline"] == "ours"]
            ideal = {r["seed"]: r for r in runs if r["set"] == "ideal"}
            figures = [("roll_deg", "platform roll (deg)"), ("pitch_deg", "platform pitch (deg)"),
                       ("legs_deg", "legs (deg)"), ("raw_x", "raw x (cm)")]
            fig, axes = plt.subplots(1, len(figures), figsize=(16, 5), sharey=True)
            for ax, (col, label) in zip(axes, figures):
                values = []
                for key in keys:
                    scale = 100.0 if col.startswith("raw_") else 1.0
                    diffs = [scale * (number(r.get(col, "")) - number(ideal[r["seed"]].get(col, ""))) for r in runs
                             if r["set"] == "only:" + key and r["seed"] in ideal]
                    diffs = [d for d in diffs if not math.isnan(d)]
                    values.append(sum(diffs) / len(diffs) if diffs else 0.0)
                ax.barh(range(len(keys)), values, color="tab:blue")
                ax.axvline(0, color="black", linewidth=0.8)
                ax.set_xlabel("added alone: " + label)
                ax.grid(True, axis="x", alpha=0.3)
            axes[0].set_yticks(range(len(keys)))
            axes[0].set_yticklabels(keys)
            fig.suptitle(scenario + ": each imperfection alone over the ideal robot (mean of the seeds' differences)")
            out = os.path.join(folder, "budget_%s.png" % scenario)
            fpr_plot_common.save_figure(fig, out, plt)
            written.append(out)
    elif design == "sweep":
        values = []
        for r in rows:
            if r["value"] not in values:
                values.append(r["value"])
        xs = [number(v) for v in values]
        if any(math.isnan(x) for x in xs):
            xs = list(range(len(values)))

        def mean(col, v):
            got = [number(r[col]) for r in rows if r["value"] == v and col in r and r[col] != ""]
            got = [g for g in got if not math.isnan(g)]
            return sum(got) / len(got) if got else math.nan

        def ok(r):  # noqa: E306
            if r.get("success", "") != "":
                return number(r["success"])
            return 1 - number(r.get("crashed", ""))

        success = [sum(ok(r) for r in rows if r["value"] == v) / max(1, sum(r["value"] == v for r in rows))
                   for v in values]
        fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5))
        a.plot(xs, [100 * s for s in success], "o-", label="success")
        a.plot(xs, [100 * mean("detection_min", v) for v in values], "s--", label="detection, worst drone")
        a.set_ylabel("%")
        a.set_ylim(-5, 105)
        a.legend()
        for col, label in (("roll_deg", "platform roll"), ("pitch_deg", "platform pitch"), ("legs_deg", "legs")):
            b.plot(xs, [mean(col, v) for v in values], "o-", label=label)
        b.set_ylabel("RMSE (deg)")
        b.legend()
        for ax in (a, b):
            ax.set_xlabel(study.get("what", study.get("key", "value")))
            ax.grid(True, alpha=0.3)
        fig.suptitle("sweep: %s (%s)" % (study.get("what", ""), study.get("scenario", "")))
        out = os.path.join(folder, "sweep.png")
        fpr_plot_common.save_figure(fig, out, plt)
        written.append(out)
    else:
        raise InputError(f"{study_path}: key 'design' must be budget or sweep, not {design!r:.40}")
    for w in written:
        print("wrote " + w)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: fpr_plot_study.py DIR")
    run_main("fpr_plot_study", main, sys.argv[1])
