"""The plotting scripts on bad input (run by ctest with /usr/bin/python3): each
error is one line naming the file and the column or key, exit 2, and a full
disk says so and leaves no cut-off PNG. Each script is first run on a valid
run or study, so that an error below is the input's, not the script's.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPTS = os.path.join(HERE, "..", "..", "scripts")
RUN_SCRIPT = os.path.join(SCRIPTS, "fpr_plot_run.py")
STUDY_SCRIPT = os.path.join(SCRIPTS, "fpr_plot_study.py")
PY = "/usr/bin/python3"

failures = 0
passed = 0


def check(name, ok, detail=""):
    global failures, passed
    print(("ok   " if ok else "FAIL ") + name + ("" if ok else ": " + detail))
    if ok:
        passed += 1
    else:
        failures += 1


def run(args):
    p = subprocess.run([PY] + args, capture_output=True, text=True, timeout=120)
    return p.returncode, p.stdout, p.stderr


def write(path, text, mode="w"):
    with open(path, mode) as f:
        f.write(text)


def make_run(d):
    os.makedirs(d, exist_ok=True)
    lines = ["t,fz_e,px,py,pz"] + [f"{0.02 * k:.2f},{29.4 + 0.01 * k},0,0,{1 + 0.001 * k}" for k in range(50)]
    write(os.path.join(d, "log.csv"), "\n".join(lines) + "\n")
    cols = ["quad", "t"] + ["att_" + c for c in ("qw", "qx", "qy", "qz")] + ["att_d_" + c for c in ("qw", "qx", "qy", "qz")]
    rows = [",".join(cols)]
    for i in range(3):
        rows += [f"{i},{0.02 * k:.2f},1,0,0,0,1,0.01,0,0" for k in range(50)]
    write(os.path.join(d, "quadrotors.csv"), "\n".join(rows) + "\n")
    write(os.path.join(d, "metrics.json"), json.dumps({"target": [0, 0, 1], "success": True, "force_true_n": 29.4}))


def expect_error(name, args, *needles):
    code, out, err = run(args)
    ok = code == 2 and all(n in err for n in needles) and "Traceback" not in err and len(err.strip().splitlines()) == 1
    check(name, ok, f"exit {code}, stderr: {err!r}")


base = tempfile.mkdtemp(prefix="fpr_plot_errors_")
try:
    # ---- fpr_plot_run.py
    good = os.path.join(base, "good")
    make_run(good)
    code, out, err = run([RUN_SCRIPT, good, good])
    check("a valid run is plotted", code == 0 and os.path.getsize(os.path.join(good, "force_z.png")) > 1000
          and os.path.exists(os.path.join(good, "position_error.png")), f"exit {code}: {err}")

    def bad_run(name, file, content, *needles, mode="w"):
        d = os.path.join(base, name)
        make_run(d)
        write(os.path.join(d, file), content, mode)
        expect_error("run: " + name, [RUN_SCRIPT, d, d], os.path.join(d, file), *needles)

    bad_run("empty_log", "log.csv", "", "no rows")
    bad_run("header_only_log", "log.csv", "t,fz_e,px,py,pz\n", "no rows")
    bad_run("no_fz_column", "log.csv", "t,px,py,pz\n0,0,0,1\n0.02,0,0,1\n", "no column 'fz_e'")
    bad_run("not_utf8", "log.csv", b"t,fz_e\n\xff\xfe\x00\x01\n", "not a text CSV", mode="wb")
    bad_run("text_in_a_number", "log.csv", "t,fz_e,px,py,pz\n0,1,0,0,1\n0.02,1,abc,0,1\n",
            "log.csv:3: column 'px': 'abc' is not a number")
    bad_run("more_cells", "log.csv", "t,fz_e,px,py,pz\n0,1,0,0,1,7\n", "more cells than the header")
    bad_run("metrics_not_json", "metrics.json", "{\"cut", "not JSON")
    bad_run("metrics_a_list", "metrics.json", "[1, 2]", "not a JSON object")
    bad_run("target_text", "metrics.json", json.dumps({"target": "x"}), "key 'target' must be [x, y, z]")
    bad_run("weight_text", "metrics.json", json.dumps({"force_true_n": "heavy"}), "key 'force_true_n' must be a number")
    bad_run("empty_quadrotors", "quadrotors.csv", "", "no rows")
    bad_run("half_a_drone", "quadrotors.csv",
            "quad,t,att_qw,att_qx,att_qy,att_qz,att_d_qw,att_d_qx,att_d_qy,att_d_qz\n0.5,0,1,0,0,0,1,0,0,0\n",
            "column 'quad' must hold drone numbers")
    expect_error("run: no such folder", [RUN_SCRIPT, os.path.join(base, "none"), os.path.join(base, "none_out")],
                 os.path.join(base, "none", "log.csv"), "no such file")

    # A full disk: libpng's "write error" was all a user saw. Needs a tmpfs of
    # our own (root, a mount namespace).
    if os.geteuid() == 0 and shutil.which("unshare"):
        # Sizes at which the first figure is cut off, or fits and the next is
        # cut off, or nothing fits: every PNG left must be whole.
        checker = os.path.join(base, "whole_pngs.py")
        write(checker, "import glob, sys\n"
                       "left = [p for p in glob.glob(sys.argv[1] + '/*') if not (p.endswith('.png') and\n"
                       "        open(p, 'rb').read().endswith(b'IEND\\xaeB`\\x82'))]\n"
                       "print('left:', sorted(left))\n")
        for size in ("8k", "20k", "24k"):
            full = os.path.join(base, "full" + size)
            os.makedirs(full)
            script = (f"mount -t tmpfs -o size={size} tmpfs '{full}' || exit 99; "
                      f"'{PY}' '{RUN_SCRIPT}' '{good}' '{full}'; echo \"exit=$?\"; '{PY}' '{checker}' '{full}'")
            p = subprocess.run(["unshare", "-m", "sh", "-c", script], capture_output=True, text=True, timeout=120)
            if "exit=" not in p.stdout:
                print("skip a full disk: cannot mount a tmpfs here: " + p.stderr.strip())
                break
            ok = ("exit=2" in p.stdout and "No space left on device" in p.stderr and "left: []" in p.stdout and
                  "Traceback" not in p.stderr)
            check(f"run: a full disk ({size}) is named, and no cut-off file is left", ok, p.stdout + p.stderr)
    else:
        print("skip a full disk: needs root and unshare for a tmpfs of its own")

    # ---- fpr_plot_study.py
    def make_study(d, design="sweep", study=None):
        os.makedirs(d, exist_ok=True)
        s = study if study is not None else {"format": "fpr-study/1", "design": design, "what": "zeta loss",
                                             "scenario": "hover", "scenarios": ["hover"], "pipelines": ["ours"],
                                             "imperfections": ["camera_latency"]}
        write(os.path.join(d, "study.json"), json.dumps(s))
        lines = ["id,scenario,seed,pipeline,set,value,status,crashed,roll_deg,pitch_deg,legs_deg,raw_x,detection_min"]
        for k, (st, v) in enumerate([("ideal", "0"), ("only:camera_latency", "0.5"), ("ideal", "0"),
                                     ("only:camera_latency", "0.5")]):
            lines.append(f"s{k},hover,{k // 2 + 1},ours,{st},{v},done,0,1.{k},1.2,1.5,0.01,0.98")
        write(os.path.join(d, "results.csv"), "\n".join(lines) + "\n")

    for design, png in (("sweep", "sweep.png"), ("budget", "budget_hover.png")):
        d = os.path.join(base, "study_" + design)
        make_study(d, design)
        code, out, err = run([STUDY_SCRIPT, d])
        check("a valid " + design + " study is plotted", code == 0 and os.path.exists(os.path.join(d, png)),
              f"exit {code}: {err}")

    def bad_study(name, study=None, results=None, *needles):
        d = os.path.join(base, "study_" + name)
        make_study(d, "budget")
        if study is not None:
            write(os.path.join(d, "study.json"), study)
        if results is not None:
            write(os.path.join(d, "results.csv"), results)
        expect_error("study: " + name, [STUDY_SCRIPT, d], d, *needles)

    bad_study("design_a_number", json.dumps({"design": 3}), None, "study.json: key 'design' must be a str")
    bad_study("no_design", json.dumps({"format": "fpr-study/1"}), None, "study.json: no key 'design'")
    bad_study("unknown_design", json.dumps({"design": "grid"}), None, "key 'design' must be budget or sweep")
    bad_study("scenarios_a_name", json.dumps({"design": "budget", "scenarios": "hover", "imperfections": []}), None,
              "study.json: key 'scenarios' must be a list")
    bad_study("study_not_json", "{", None, "study.json: not JSON")
    bad_study("no_status_column", None, "id,scenario,seed,pipeline,set,value\ns1,hover,1,ours,ideal,0\n",
              "results.csv: no column 'status'")
    expect_error("study: no such folder", [STUDY_SCRIPT, os.path.join(base, "nothing")], "study.json: no such file")
finally:
    shutil.rmtree(base, ignore_errors=True)

print(f"{passed} passed, {failures} failed")
sys.exit(1 if failures else 0)
