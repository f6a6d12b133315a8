#!/usr/bin/env bash
# Are this tree's outputs the same as those of another revision?
#
#   bench/same_outputs.sh REV
#
# Builds `eda` at REV (in a temporary git worktree, its own target directory) and here, runs
# both on `eda reproduce` and on every file in tasks/ (this tree's task files for both), and
# compares every log.csv byte for byte and every metrics.json value for value (bit for bit;
# the wall-clock keys `wall_time_s` and `faster_than_real_time` aside). Exit 0 when all agree.
set -euo pipefail
rev=${1:?usage: bench/same_outputs.sh REV}
top=$(git rev-parse --show-toplevel)
cd "$top"
work=$(mktemp -d)
trap 'git worktree remove --force "$work/old" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
git worktree add --detach "$work/old" "$rev" >/dev/null
echo "building $rev ..."
(cd "$work/old" && CARGO_TARGET_DIR="$work/target-old" cargo build --release -q -p eda-cli)
echo "building this tree ..."
cargo build --release -q -p eda-cli
old="$work/target-old/release/eda"
new="$top/target/release/eda"
for side in old new; do
  bin=${!side}
  "$bin" reproduce --tasks "$top/tasks" --out "$work/$side/reproduce" >/dev/null
  for f in "$top"/tasks/*.toml; do
    "$bin" run "$f" --out "$work/$side/run" >/dev/null
  done
done
python3 - "$work/old" "$work/new" <<'PY'
import json, pathlib, sys
old, new = map(pathlib.Path, sys.argv[1:])
wall = {"wall_time_s", "faster_than_real_time"}
bad = 0
files = sorted(p.relative_to(old) for p in old.rglob("*") if p.name in ("log.csv", "metrics.json"))
for rel in files:
    a, b = old / rel, new / rel
    if not b.exists():
        print(f"missing in this tree: {rel}"); bad += 1; continue
    if rel.name == "log.csv":
        same = a.read_bytes() == b.read_bytes()
    else:
        ja, jb = (json.loads(x.read_text()) for x in (a, b))
        for j in (ja, jb):
            for k in wall:
                j.pop(k, None)
        same = ja == jb  # floats parsed from the shortest round-trip text: equal iff the bits are
    print(("same     " if same else "DIFFERENT"), rel)
    bad += not same
print(f"{len(files) - bad} of {len(files)} files the same")
sys.exit(1 if bad else 0)
PY
