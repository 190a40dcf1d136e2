#!/usr/bin/env bash
# The README's two commands and .ci/run say the same thing: the second
# command (set up, build, test) is exactly what .ci/run runs, the first
# (set up, build the release preset, fly) builds a preset the second builds
# too, and every preset either names has a workflow in CMakePresets.json.
# Fails naming what differs.
set -euo pipefail
root=${1:?usage: readme_commands_test.sh SOURCE_DIR}
readme="$root/README.md"
ci="$root/.ci/run"
fail() { echo "readme_commands_test: $*" >&2; exit 1; }

# The shell blocks of the README's quick start, in order: the first two
# commands starting with "bash scripts/setup".
mapfile -t commands < <(awk '/^```sh$/{inside=1; next} /^```$/{inside=0} inside && /^bash scripts\/setup/' "$readme")
[[ ${#commands[@]} -ge 2 ]] || fail "README.md: expected two commands starting 'bash scripts/setup', found ${#commands[@]}"
main=${commands[0]}
tests=${commands[1]}
ci_line=$(grep -E '^bash scripts/setup' "$ci" || true)
[[ -n "$ci_line" ]] || fail ".ci/run: no line starting 'bash scripts/setup'"
[[ "$ci_line" == "$tests" ]] || fail "the README's test command and .ci/run differ:
  README:  $tests
  .ci/run: $ci_line"

presets() { grep -oE -- '--preset [A-Za-z0-9_-]+' <<<"$1" | awk '{print $2}' | sort -u; }
for p in $(presets "$main"); do
  presets "$tests" | grep -qx "$p" || fail "the README's first command builds preset '$p', which CI (.ci/run) never builds"
done
for p in $(presets "$main") $(presets "$tests"); do
  /usr/bin/python3 - "$root/CMakePresets.json" "$p" <<'PY' || fail "CMakePresets.json has no workflow preset '$p'"
import json, sys
d = json.load(open(sys.argv[1]))
sys.exit(0 if any(w["name"] == sys.argv[2] for w in d.get("workflowPresets", [])) else 1)
PY
done
# A user's preset never turns warnings into errors (a newer compiler must not stop it).
/usr/bin/python3 - "$root/CMakePresets.json" $(presets "$main") <<'PY' || fail "the README's first command builds with FPR_WARNINGS_AS_ERRORS on"
import json, sys
d = json.load(open(sys.argv[1]))
conf = {c["name"]: c for c in d["configurePresets"]}
def value(name):
    c = conf[name]
    v = c.get("cacheVariables", {}).get("FPR_WARNINGS_AS_ERRORS")
    if v is None and "inherits" in c:
        parents = c["inherits"] if isinstance(c["inherits"], list) else [c["inherits"]]
        for p in parents:
            v = value(p)
            if v is not None:
                break
    return v
for p in sys.argv[2:]:
    if str(value(p)).upper() in ("ON", "TRUE", "1"):
        sys.exit(1)
PY
echo "readme_commands_test: the README's two commands and .ci/run agree ($(presets "$tests" | tr '\n' ' '))"
