#!/usr/bin/env bash
# Pinocchio (PyPI `pin`, its C++ headers and libraries) side by side with eda's criterion benches
# on the same machine in one run, then the ratios against Pinocchio's fastest correct form of
# each row (every form is timed and shown). Also checks that both give the same M(q), RNEA and
# ABA at one state, for the iiwa14, the FR3 and the UR5 one after the other. Needs: pip install
# pin; apt-get install libeigen3-dev g++. PYTHON may name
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
# each of eda's URDFs; the C++ benchmark rebuilds the same model from the dump, its armature
# read from the URDF's Drake transmissions as eda reads them. One arm after the other, in one
# run: the iiwa14 (built in), the FR3 and the UR5.
ARMS="iiwa14:models/iiwa14.urdf:flange fr3:models/fr3.urdf:link8 ur5:models/ur5.urdf:tool0"
for spec in $ARMS; do
  IFS=: read -r arm urdf tip <<<"$spec"
  "$PY" - "$urdf" "$tip" "$OUT/$arm.model.txt" <<'PY'
import sys, xml.etree.ElementTree as ET, pinocchio as pin
urdf, tip, out = sys.argv[1:]
m = pin.buildModelFromUrdf(urdf)
# armature = rotor inertia × gear ratio², per joint name, from Drake-style transmissions
armature = {}
for t in ET.parse(urdf).getroot().iter("transmission"):
    joint = t.find("joint").get("name")
    values = {c.tag.split("}")[-1]: float(c.get("value")) for c in t.iter() if c.get("value")}
    armature[joint] = values.get("rotor_inertia", 0.0) * values.get("gear_ratio", 1.0) ** 2
fr = m.frames[m.getFrameId(tip)]
with open(out, "w") as f:
    T = fr.placement
    f.write(" ".join(str(x) for x in [m.njoints - 1, fr.parentJoint, *T.rotation.flatten(), *T.translation]) + "\n")
    for i in range(1, m.njoints):
        X, I = m.jointPlacements[i], m.inertias[i]
        axis = {"JointModelRX": "X", "JointModelRY": "Y", "JointModelRZ": "Z"}[m.joints[i].shortname()]
        v = [axis, m.parents[i], *X.rotation.flatten(), *X.translation, I.mass, *I.lever]
        J = I.inertia
        v += [J[0, 0], J[0, 1], J[1, 1], J[0, 2], J[1, 2], J[2, 2]]
        v += [m.lowerPositionLimit[i - 1], m.upperPositionLimit[i - 1], armature.get(m.names[i], 0.0)]
        f.write(" ".join(x if isinstance(x, str) else str(x) if isinstance(x, int) else repr(float(x)) for x in v) + "\n")
PY
  "$OUT/pinocchio_bench" "$OUT/$arm.model.txt" "$arm" > "$OUT/$arm.pinocchio.txt"
done
cargo bench -p eda --bench dynamics -- --warm-up-time 1 --measurement-time 3 >/dev/null 2>&1
cargo bench -p eda-sim --bench sim -- --warm-up-time 1 --measurement-time 3 control_step >/dev/null 2>&1
cargo build -q --release -p eda-cli
python3 - "$OUT" $ARMS <<'PY'
import json, subprocess, sys
out, arms = sys.argv[1], sys.argv[2:]
print(f"{'arm':<7} {'work':<24} {'eda µs':>8} {'general':>8} {'Pinocchio µs':>13} {'eda/Pinocchio':>14}  Pinocchio's fastest form (others)")
for spec in arms:
    arm, urdf, tip = spec.split(":")
    forms, checks = {}, {}
    for line in open(f"{out}/{arm}.pinocchio.txt"):
        k, *v = line.split()
        if k.startswith("check_"):
            checks[k[6:]] = [float(x) for x in v]
        elif k != "sink":
            row, form = k.split("/", 1)
            forms.setdefault(row, []).append((float(v[0]), form))
    # eda's criterion bench of each row
    bench = {"control_tick": "control_step_iiwa14_joint_position_orientation"}
    for row, timed in forms.items():
        timed.sort()
        p, form = timed[0]
        path = bench.get(row, f"{arm}/{row}")
        median = lambda path: json.load(open(f"target/criterion/{path}/new/estimates.json"))["median"]["point_estimate"] / 1000
        e = median(path)
        # the general path on the same arm (the loader picks the revolute-chain path)
        g = f"{median(f'{arm}/general_{row}'):8.3f}" if row in ("fk_tool_pose_jacobian", "rnea", "crba", "aba") else f"{'–':>8}"
        others = ", ".join(f"{f} {t:.3f}" for t, f in timed[1:])
        print(f"{arm:<7} {row:<24} {e:8.3f} {g} {p:13.3f} {e / p:14.2f}  {form}" + (f" ({others})" if others else ""))
    # the same state through eda's CLI (its model of the same URDF)
    q = checks["q"]
    n = len(q)
    state = [{"q": q, "qd": [0.3, -0.2, 0.5, 0.1, -0.4, 0.6, 0.2][:n], "qdd": [float(i + 1) for i in range(n)], "tau": [float(i + 1) for i in range(n)]}]
    with open(f"{out}/{arm}.states.json", "w") as f:
        json.dump(state, f)
    model = [] if arm == "iiwa14" else [urdf]
    eda = subprocess.run(["target/release/eda", "model", *model, "--json", "--states", f"{out}/{arm}.states.json"],
                         check=True, capture_output=True, text=True).stdout
    s = json.loads(eda)["states"][0]
    M = [x for row in s["mass_matrix"] for x in row]
    for name, mine in (("M", M), ("rnea", s["rnea"]), ("aba", s["aba"])):
        err = max(abs(a - b) for a, b in zip(mine, checks[name]))
        print(f"{arm:<7} value check {name:<5} max |eda − Pinocchio| = {err:.2e}")
PY
