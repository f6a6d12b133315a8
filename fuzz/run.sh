#!/usr/bin/env bash
# Coverage-guided fuzzing with libFuzzer on a stable toolchain: the same instrumentation
# cargo-fuzz adds (sanitizer coverage, no address sanitizer), RUNS inputs per target (default
# 100 000), each under 4 GB of memory (libFuzzer's -rss_limit_mb and ulimit -v), seeded with
# the repository's own task files, demonstrations and URDFs, a calibration file and tune
# arguments.
#   fuzz/run.sh [RUNS]        (corpora in fuzz/corpus/, crashes in fuzz/artifacts/)
# With cargo-fuzz and a nightly toolchain: cd fuzz && cargo +nightly fuzz run decode_monitoring
set -euo pipefail
cd "$(dirname "$0")"
runs="${1:-100000}"
target="$(rustc -vV | sed -n 's/^host: //p')"
RUSTFLAGS="--cfg fuzzing -Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares -Cdebug-assertions -Coverflow-checks" \
  cargo build --release --target "$target" --target-dir target
mkdir -p corpus/task_file corpus/demonstration corpus/urdf corpus/calibration_file corpus/tune_argument
cp ../tasks/*.toml corpus/task_file/ 2>/dev/null || true
cp ../data/lasa/GShape_1.csv ../data/lasa/Angle_1.csv corpus/demonstration/ 2>/dev/null || true
cp ../models/*.urdf corpus/urdf/ 2>/dev/null || true
mkdir -p corpus/calibration_log && cp seeds/calibration_log/*.csv corpus/calibration_log/
printf '[fit]\nended = "converged"\niterations = 12\n[environment.sim]\narmature_scale = [0.5, 0.75, 1, 1.25, 1.5, 1.75, 2]\ntorque_lag_s = 0.003\npayload = { mass_kg = 1.5, com_m = [0, 0.01, 0.05] }\n' > corpus/calibration_file/seed.toml
printf 'phases[rest].position[0].stiffness=100..2000:log' > corpus/tune_argument/seed1
printf 'phases[0].position[0].trajectory[1].radius_m=0.005..0.02' > corpus/tune_argument/seed2
printf 'rest.tracking_final_m<=0.01' > corpus/tune_argument/seed3
ulimit -v 4194304
for t in decode_monitoring decode_command task_file demonstration urdf calibration_log calibration_file tune_argument; do
  mkdir -p "corpus/$t" "artifacts/$t"
  echo "== $t"
  "target/$target/release/$t" "corpus/$t" -runs="$runs" -max_len=65536 -rss_limit_mb=4096 \
    -malloc_limit_mb=4096 -artifact_prefix="artifacts/$t/" 2>&1 | grep -E "^(Done|==|#[0-9]+ +DONE)|panicked|ERROR|SUMMARY" | tail -3
done
