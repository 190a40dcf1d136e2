"""What fpr_plot_run.py and fpr_plot_study.py share: reading the toolkit's CSV
and JSON files, writing a figure, and turning Python's own exceptions into one
line a user can act on (they used to see KeyError 't', a TypeError or a
UnicodeDecodeError, and libpng's "write error" on a full disk).

Installed beside the two scripts (share/fpr/scripts), which import it from
their own folder.
"""
import csv
import json
import math
import os
import sys


class InputError(Exception):
    """A problem with the files read or written, said so a user can act on it."""


def read_csv(path, need_rows=False, numeric=True):
    """The CSV's columns by name: lists of floats (an empty cell is NaN), or of
    strings with numeric=False. An empty file is {} (an error with need_rows)."""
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
            raise InputError(f"{path}: no rows (the run was cut short, or the file is not the toolkit's)")
        return {}
    columns = {}
    for k in rows[0]:
        if k is None:  # DictReader's key for cells beyond the header
            raise InputError(f"{path}:2: more cells than the header has columns")
        values = []
        for line, r in enumerate(rows, start=2):
            v = r.get(k)
            if not numeric:
                values.append("" if v is None else v)
                continue
            if v is None or v == "":
                values.append(math.nan)
                continue
            try:
                values.append(float(v))
            except ValueError:
                raise InputError(f"{path}:{line}: column '{k}': '{v}' is not a number")
        columns[k] = values
    return columns


def need_columns(path, columns, names):
    """Refuses a CSV that lacks a column the plots need, naming it."""
    missing = [n for n in names if n not in columns]
    if missing:
        raise InputError(f"{path}: no column {', '.join(repr(m) for m in missing)} "
                         "(a file of another version of the toolkit, or not the toolkit's)")


def read_json_object(path, missing_ok=False):
    """A JSON object from a file ({} when absent and missing_ok)."""
    try:
        with open(path, encoding="utf-8") as f:
            value = json.load(f)
    except FileNotFoundError:
        if missing_ok:
            return {}
        raise InputError(f"{path}: no such file")
    except (ValueError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: not JSON ({e})")
    if not isinstance(value, dict):
        raise InputError(f"{path}: not a JSON object")
    return value


def json_value(path, obj, key, kind, default=None):
    """obj[key] checked to be of `kind` (str, list, (int, float), ...); the
    default when absent. The error names the file and the key."""
    if key not in obj:
        if default is not None:
            return default
        raise InputError(f"{path}: no key '{key}'")
    value = obj[key]
    if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
        names = kind.__name__ if isinstance(kind, type) else " or ".join(k.__name__ for k in kind)
        raise InputError(f"{path}: key '{key}' must be a {names}, not {type(value).__name__} {value!r:.40}")
    return value


def save_figure(fig, path, plt):
    """Writes the figure to a temporary beside `path`, then renames it: a full
    disk leaves the old figure or none, never a cut-off PNG."""
    tmp = path + ".partial.png"
    try:
        fig.tight_layout()
        fig.savefig(tmp, dpi=90)
        os.replace(tmp, path)
    except OSError as e:
        try:
            os.remove(tmp)
        except OSError:
            pass
        raise InputError(f"{path}: cannot write ({e.strerror or e})")
    finally:
        plt.close(fig)


def run_main(name, fn, *args):
    """Calls fn(*args); every error is one line on stderr, then exit 2."""
    try:
        fn(*args)
    except InputError as e:
        print(f"{name}: {e}", file=sys.stderr)
        sys.exit(2)
    except KeyError as e:
        print(f"{name}: {args[0]}: a column or key the plots need is missing: {e}", file=sys.stderr)
        sys.exit(2)
    except (TypeError, ValueError) as e:
        print(f"{name}: {args[0]}: a value of the wrong type in its files: {e}", file=sys.stderr)
        sys.exit(2)
    except OSError as e:
        print(f"{name}: {e.filename or args[-1]}: {e.strerror or e}", file=sys.stderr)
        sys.exit(2)
