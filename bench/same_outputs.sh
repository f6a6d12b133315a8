#!/usr/bin/env bash
# Are this tree's outputs the same as those of another revision?
#
#   bench/same_outputs.sh REV [TOL]
#
# Builds `eda` at REV (in a temporary git worktree, its own target directory; or takes the
# binary OLD_BIN names) and here, runs both on `eda reproduce` and on every file in tasks/ (this
# tree's task files for both), and compares every log.csv byte for byte and every metrics.json
# value for value (bit for bit; the wall-clock keys `wall_time_s` and `faster_than_real_time`
# aside). With TOL, numbers agree when |a − b| ≤ TOL · max(1, |a|), and each file's largest
# such relative difference is printed (for changes that reorder exact arithmetic). Exit 0 when
# all agree.
set -euo pipefail
rev=${1:?usage: bench/same_outputs.sh REV [TOL]}
tol=${2:-0}
top=$(git rev-parse --show-toplevel)
cd "$top"
work=$(mktemp -d)
trap 'git worktree remove --force "$work/old" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
if [ -n "${OLD_BIN:-}" ]; then
  old=$OLD_BIN
else
  git worktree add --detach "$work/old" "$rev" >/dev/null
  echo "building $rev ..."
  (cd "$work/old" && CARGO_TARGET_DIR="$work/target-old" cargo build --release -q -p eda-cli)
  old="$work/target-old/release/eda"
fi
echo "building this tree ..."
cargo build --release -q -p eda-cli
new="$top/target/release/eda"
for side in old new; do
  bin=${!side}
  "$bin" reproduce --tasks "$top/tasks" --out "$work/$side/reproduce" >/dev/null
  for f in "$top"/tasks/*.toml; do
    "$bin" run "$f" --out "$work/$side/run" >/dev/null
  done
done
python3 - "$work/old" "$work/new" "$tol" <<'PY'
import csv, json, pathlib, sys
old, new = map(pathlib.Path, sys.argv[1:3])
tol = float(sys.argv[3])
wall = {"wall_time_s", "faster_than_real_time"}
bad = 0

def reldiff(x, y):
    return abs(x - y) / max(1.0, abs(x))

def worst(x, y):
    """The largest relative difference of two parsed values; inf where they differ otherwise."""
    if isinstance(x, bool) or isinstance(y, bool) or not isinstance(x, (int, float)) or not isinstance(y, (int, float)):
        if isinstance(x, dict) and isinstance(y, dict) and x.keys() == y.keys():
            return max([worst(x[k], y[k]) for k in x] or [0.0])
        if isinstance(x, list) and isinstance(y, list) and len(x) == len(y):
            return max([worst(a, b) for a, b in zip(x, y)] or [0.0])
        return 0.0 if x == y else float("inf")
    return reldiff(float(x), float(y))

def cells(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))

files = sorted(p.relative_to(old) for p in old.rglob("*") if p.name in ("log.csv", "metrics.json"))
for rel in files:
    a, b = old / rel, new / rel
    if not b.exists():
        print(f"missing in this tree: {rel}"); bad += 1; continue
    if rel.name == "log.csv":
        same = a.read_bytes() == b.read_bytes()
        if not same and tol > 0:
            ca, cb = cells(a), cells(b)
            if len(ca) == len(cb) and ca[0] == cb[0] and all(len(x) == len(y) for x, y in zip(ca, cb)):
                d, col = max(((worst(float(x), float(y)), h) for ra, rb in zip(ca[1:], cb[1:]) for h, x, y in zip(ca[0], ra, rb)), default=(0.0, ""))
                rel = f"{rel} ({col})"
            else:
                d = float("inf")
    else:
        ja, jb = (json.loads(x.read_text()) for x in (a, b))
        for j in (ja, jb):
            for k in wall:
                j.pop(k, None)
        same = ja == jb  # floats parsed from the shortest round-trip text: equal iff the bits are
        if not same and tol > 0:
            d = worst(ja, jb)
            keys = [k for k in ja if isinstance(ja[k], (int, float)) and worst(ja[k], jb.get(k)) == d]
            phases = [m for p, q in zip(ja.get("phases", []), jb.get("phases", [])) for m in p.get("metrics", {}) if worst(p["metrics"][m], q["metrics"].get(m)) == d]
            rel = f"{rel} ({', '.join(keys + phases)})"
    if not same and tol > 0:
        print(("within   " if d <= tol else "DIFFERENT"), f"{d:.1e}", rel)
        same = d <= tol
    else:
        print(("same     " if same else "DIFFERENT"), rel)
    bad += not same
print(f"{len(files) - bad} of {len(files)} files the same")
sys.exit(1 if bad else 0)
PY
