#!/usr/bin/env bash
# movement_primitives (PyPI; its rollout with the fastest of its step functions) and eda's DMP
# criterion benches in one session, and the ratios. Needs: pip install movement-primitives
# pytransform3d. PYTHON may name the interpreter that has them (default python3).
set -euo pipefail
cd "$(dirname "$0")/.."
DEMO=data/lasa/Angle_1.csv
"${PYTHON:-python3}" bench/compare_dmp.py "$DEMO" > target/compare_dmp.json
cargo bench -p eda --bench dmp -- --warm-up-time 1 --measurement-time 3 >/dev/null 2>&1
python3 - <<'PY'
import json
mp = json.load(open("target/compare_dmp.json"))
est = lambda k: json.load(open(f"target/criterion/dmp/{k}/new/estimates.json"))["median"]["point_estimate"] * 1e-9
rows = [("learn 2-D, P = 2331, N = 100", est("learn_2d_p2331_n100"), mp["learn_s"]),
        ("rollout 7 s at 1 ms", est("rollout_7s_at_1ms"), mp["rollout_s"])]
print(f"{'work':<32} {'eda ms':>8} {'movement_primitives ms':>23} {'speed-up':>9}")
for name, e, m in rows:
    print(f"{name:<32} {e * 1e3:8.3f} {m * 1e3:23.3f} {m / e:8.1f}x")
print("movement_primitives' rollout forms (ms):", ", ".join(f"{k} {v * 1e3:.1f}" for k, v in mp["rollout_forms_s"].items()),
      f"; the baseline is {mp['rollout_form']}")
PY
