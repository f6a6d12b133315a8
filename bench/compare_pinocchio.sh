#!/usr/bin/env bash
# Pinocchio (PyPI `pin`, its C++ headers and libraries) side by side with eda's criterion benches
# on the same machine in one run, then the ratios against Pinocchio's fastest correct form of
# each row (every form is timed and shown). Also checks that both give the same M(q), RNEA and
# ABA at one state. Needs: pip install pin; apt-get install libeigen3-dev g++. PYTHON may name
# the interpreter that has pin (default python3).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
SP=$("$PY" -c "import site; print(site.getsitepackages()[0])")
PREFIX="$SP/cmeel.prefix"
OUT=target/bench-pinocchio
mkdir -p "$OUT"
if [ ! -x "$OUT/pinocchio_bench" ] || [ bench/pinocchio_bench.cpp -nt "$OUT/pinocchio_bench" ]; then
  echo "building the Pinocchio reference (about 2 minutes)..." >&2
  g++ -O3 -DNDEBUG -std=c++17 $(pkg-config --cflags eigen3) -I"$PREFIX/include" \
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
    -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
    bench/pinocchio_bench.cpp -o "$OUT/pinocchio_bench" \
    -L"$PREFIX/lib" -lpinocchio_default -Wl,-rpath,"$PREFIX/lib"
fi
# Pinocchio's URDF parser (Python bindings; the wheel lacks the urdfdom headers for C++) reads
# eda's URDF; the C++ benchmark rebuilds the same model from the dump.
"$PY" - models/iiwa14.urdf "$OUT/model.txt" <<'PY'
import sys, pinocchio as pin
m = pin.buildModelFromUrdf(sys.argv[1])
with open(sys.argv[2], "w") as f:
    for i in range(1, m.njoints):
        X, I = m.jointPlacements[i], m.inertias[i]
        assert m.joints[i].shortname() == "JointModelRZ"
        v = [m.parents[i], *X.rotation.flatten(), *X.translation, I.mass, *I.lever]
        J = I.inertia
        v += [J[0, 0], J[0, 1], J[1, 1], J[0, 2], J[1, 2], J[2, 2]]
        v += [m.lowerPositionLimit[i - 1], m.upperPositionLimit[i - 1]]
        f.write(" ".join(repr(float(x)) if not isinstance(x, int) else str(x) for x in v) + "\n")
PY
"$OUT/pinocchio_bench" "$OUT/model.txt" > "$OUT/pinocchio.txt"
cargo bench -p eda --bench dynamics -- --warm-up-time 1 --measurement-time 3 >/dev/null 2>&1
cargo bench -p eda-sim --bench sim -- --warm-up-time 1 --measurement-time 3 control_step >/dev/null 2>&1
cargo run -q --release -p eda-cli -- model --json --states <(echo '[{"q":[0.1,0.5,-0.3,-1.2,0.4,0.8,-0.2],"qd":[0.3,-0.2,0.5,0.1,-0.4,0.6,0.2],"qdd":[1,2,3,4,5,6,7],"tau":[1,2,3,4,5,6,7]}]') > "$OUT/eda.json"
python3 - "$OUT" <<'PY'
import json, sys
out = sys.argv[1]
forms = {}
checks = {}
for line in open(f"{out}/pinocchio.txt"):
    k, *v = line.split()
    if k.startswith("check_"):
        checks[k[6:]] = [float(x) for x in v]
    elif k != "sink":
        row, form = k.split("/", 1)
        forms.setdefault(row, []).append((float(v[0]), form))
# eda's criterion bench of each row
bench = {"control_tick": "control_step_iiwa14_joint_position_orientation"}
print(f"{'work':<24} {'eda µs':>8} {'Pinocchio µs':>13} {'eda/Pinocchio':>14}  Pinocchio's fastest form (others)")
for row, timed in forms.items():
    timed.sort()
    p, form = timed[0]
    path = bench.get(row, f"iiwa14/{row}")
    e = json.load(open(f"target/criterion/{path}/new/estimates.json"))["median"]["point_estimate"] / 1000
    others = ", ".join(f"{f} {t:.3f}" for t, f in timed[1:])
    print(f"{row:<24} {e:8.3f} {p:13.3f} {e / p:14.2f}  {form}" + (f" ({others})" if others else ""))
s = json.load(open(f"{out}/eda.json"))["states"][0]
M = [x for row in s["mass_matrix"] for x in row]
for name, mine in (("M", M), ("rnea", s["rnea"]), ("aba", s["aba"])):
    err = max(abs(a - b) for a, b in zip(mine, checks[name]))
    print(f"value check {name:<5} max |eda − Pinocchio| = {err:.2e}")
PY
