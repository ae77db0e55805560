#!/usr/bin/env bash
# Builds the fuzz targets with libFuzzer's coverage instrumentation on the stable toolchain
# and runs each for RUNS executions (default 1000000) or SECONDS seconds, whichever ends
# first, from its corpus in fuzz/corpus/TARGET (new inputs it finds go to fuzz/found/TARGET,
# which `-merge=1` can fold into the corpus; crashes land in fuzz/artifacts/TARGET). Usage: fuzz/run.sh [RUNS] [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")"
runs=${1:-1000000}
seconds=${2:-600}
shift $(( $# > 2 ? 2 : $# ))
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(scenario checkpoint grid ffi)
# What cargo-fuzz passes for `--sanitizer none`: coverage counters and comparison tracing
# from LLVM's sancov pass, all stable codegen options.
export RUSTFLAGS="--cfg fuzzing -Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares -Cllvm-args=-sanitizer-coverage-stack-depth \
-Cdebug-assertions -Coverflow-checks"
# With an explicit --target the flags reach the targets and not the build scripts.
triple=$(rustc -vV | sed -n 's/^host: //p')
cargo build --release --bins --target "$triple"
bin="target/$triple/release"
for t in "${targets[@]}"; do
    mkdir -p "corpus/$t" "found/$t" "artifacts/$t"
    echo "== fuzz $t: $runs runs or ${seconds}s"
    # -timeout: a hang is an input that takes 10 s; -malloc_limit_mb: one allocation past
    # 512 MiB is a finding (the library's own bound is 256 MiB, meniscus_fuzz::MEMORY_LIMIT);
    # -rss_limit_mb: the whole process past 2 GiB is one too.
    "$bin/$t" "found/$t" "corpus/$t" -runs="$runs" -max_total_time="$seconds" -timeout=10 \
        -malloc_limit_mb=512 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
        -artifact_prefix="artifacts/$t/" 2>&1 | tail -n 25
done
