#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/fuzz_*.cpp) with clang, ASan and UBSan in
# build-fuzz/ and runs each for SECONDS, one after another, one process on one core.
#   scripts/fuzz.sh SECONDS [TARGET...]     targets: bvh labels config dofs shard (default: all)
# The working corpus is build-fuzz/corpus/TARGET (kept between runs and minimised
# after each), seeded from tests/fuzz/seeds/TARGET and tests/fuzz-regressions/TARGET. A crash, leak, timeout
# or OOM is copied to tests/fuzz-regressions/TARGET/ (ctest replays that folder) and
# the script exits 1. Needs clang and libclang-rt-14-dev (scripts/install-deps.sh --clang).
set -euo pipefail
cd "$(dirname "$0")/.."

if [ $# -lt 1 ] || ! [[ $1 =~ ^[0-9]+$ ]]; then
  echo "usage: scripts/fuzz.sh SECONDS [TARGET...]" >&2
  exit 2
fi
secs=$1
shift
if [ $# -gt 0 ]; then
  targets=("$@")
else
  targets=()
  for f in tests/fuzz/fuzz_*.cpp; do
    n=$(basename "$f" .cpp)
    targets+=("${n#fuzz_}")
  done
fi
for t in "${targets[@]}"; do
  [ -f "tests/fuzz/fuzz_$t.cpp" ] || { echo "fuzz: no target '$t' (tests/fuzz/fuzz_$t.cpp)" >&2; exit 2; }
done

BUILD=build-fuzz  # CMakePresets.json, preset fuzz
if ! command -v clang++ > /dev/null || ! ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a > /dev/null 2>&1; then
  echo "fuzz: needs clang++ and libFuzzer: run scripts/install-deps.sh --clang" >&2
  exit 1
fi
# -O1 -g without NDEBUG: the library's and Eigen's assertions stay on while fuzzing.
cmake --preset fuzz > /dev/null
cmake --build "$BUILD" -j "${JOBS:-1}" --target "${targets[@]/#/fuzz_}"

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export OMP_NUM_THREADS=1  # one core (the transfer's OpenMP regions would take all)
found=0
summary=()
for t in "${targets[@]}"; do
  corpus=$BUILD/corpus/$t
  artifacts=$BUILD/artifacts/$t
  regressions=tests/fuzz-regressions/$t
  log=$BUILD/fuzz-$t.log
  mkdir -p "$corpus" "$artifacts"
  inputs=("$corpus" "tests/fuzz/seeds/$t")
  [ -d "$regressions" ] && inputs+=("$regressions")
  dict=()
  [ -f "tests/fuzz/$t.dict" ] && dict=("-dict=tests/fuzz/$t.dict")
  echo "fuzz: $t for ${secs} s (log $log)"
  rc=0
  "$BUILD/fuzz_$t" "${inputs[@]}" "${dict[@]}" -max_total_time="$secs" -print_final_stats=1 \
    -artifact_prefix="$artifacts/" -timeout=10 -rss_limit_mb=2048 -max_len=4096 > "$log" 2>&1 || rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  last=$(grep -E '^#[0-9]+' "$log" | tail -1 || true)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<< "$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<< "$last")
  corp=$(sed -n 's/.* corp: \([0-9]*\/[0-9]*[a-zA-Z]*\).*/\1/p' <<< "$last")
  line="$t: ${execs:-?} executions, ${rate:-?} exec/s, cov ${cov:-?}, ft ${ft:-?}, corp ${corp:-?}"
  line="$line ($(ls "$corpus" | wc -l) files in $corpus)"
  new=()
  for a in "$artifacts"/crash-* "$artifacts"/leak-* "$artifacts"/timeout-* "$artifacts"/oom-*; do
    [ -e "$a" ] || continue
    mkdir -p "$regressions"
    if [ ! -e "$regressions/$(basename "$a")" ]; then
      cp "$a" "$regressions/"
      new+=("$regressions/$(basename "$a")")
    fi
  done
  if [ "$rc" -eq 0 ]; then
    # Keep the working corpus minimal: only the inputs that add coverage.
    rm -rf "$corpus.min" && mkdir "$corpus.min"
    "$BUILD/fuzz_$t" -merge=1 "$corpus.min" "$corpus" > "$BUILD/merge-$t.log" 2>&1 &&
      rm -rf "$corpus" && mv "$corpus.min" "$corpus"
    line="$line, minimised to $(ls "$corpus" | wc -l) files"
  fi
  if [ "$rc" -ne 0 ] || [ ${#new[@]} -gt 0 ]; then
    found=1
    line="$line, FAILED (exit $rc)"
    grep -m1 -E 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|fuzz property violated' "$log" || true
    for f in "${new[@]}"; do echo "fuzz: new regression input $f"; done
  fi
  echo "fuzz: $line"
  summary+=("$line")
done
echo "== fuzz summary (${secs} s per target)"
printf '%s\n' "${summary[@]}"
if [ "$found" -ne 0 ]; then
  echo "fuzz: failures above. Fix them in lib/, check that ctest -L fuzz fails without the fix and" \
       "passes with it, then commit the files in tests/fuzz-regressions/ with the fix." >&2
  exit 1
fi
