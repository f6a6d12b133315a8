#!/usr/bin/env bash
# Coverage-guided fuzzing of the FRI decoders with libFuzzer on a stable toolchain: the same
# instrumentation cargo-fuzz adds (sanitizer coverage, no address sanitizer), for SECONDS each.
#   fuzz/run.sh [SECONDS]        (default 60; corpora in fuzz/corpus/, crashes in fuzz/artifacts/)
# With cargo-fuzz and a nightly toolchain: cd fuzz && cargo +nightly fuzz run decode_monitoring
set -euo pipefail
cd "$(dirname "$0")"
seconds="${1:-60}"
target="$(rustc -vV | sed -n 's/^host: //p')"
RUSTFLAGS="--cfg fuzzing -Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares -Cdebug-assertions -Coverflow-checks" \
  cargo build --release --target "$target" --target-dir target
for t in decode_monitoring decode_command; do
  mkdir -p "corpus/$t" "artifacts/$t"
  "target/$target/release/$t" "corpus/$t" -max_total_time="$seconds" -max_len=1600 \
    -artifact_prefix="artifacts/$t/" 2>&1 | tail -1
done
