"""Unit checks of the plotting script's angle handling (run by ctest with /usr/bin/python3)."""
import importlib.util
import math
import os
import sys

spec = importlib.util.spec_from_file_location(
    "fpr_plot_run", os.path.join(os.path.dirname(__file__), "..", "..", "scripts", "fpr_plot_run.py"))
plot = importlib.util.module_from_spec(spec)
spec.loader.exec_module(plot)

failures = 0


def check(name, got, want):
    global failures
    ok = len(got) == len(want) and all(
        (math.isnan(g) and math.isnan(w)) or abs(g - w) < 1e-9 for g, w in zip(got, want))
    print(("ok   " if ok else "FAIL ") + name + ": " + str(got))
    failures += 0 if ok else 1


# A truth crossing +180 degrees (unwrapped to 181) and an estimate that reads -179 there: drawn at 181,
# beside its truth, not 360 degrees away.
truth = plot.unwrap_deg([178.0, 179.5, -179.0, -178.0])
check("truth unwrapped", truth, [178.0, 179.5, 181.0, 182.0])
check("estimate against the truth", plot.unwrap_against([179.0, -179.5, -179.2, float("nan")], truth),
      [179.0, 180.5, 180.8, float("nan")])
print(f"{2 - failures} passed, {failures} failed")
sys.exit(1 if failures else 0)
