#!/usr/bin/env bash
# Builds the case-loader fuzz target (tests/fuzz/) with Debian's clang-14 libFuzzer plus
# address and undefined-behaviour sanitizers, seeds the corpus from cases/, tests/bad-cases/
# and tests/fuzz/seeds/ ("#set " lines there are overrides), and fuzzes for a bounded time.
# Any crash, sanitizer report or escaped exception fails.
# Usage: scripts/fuzz.sh [SECONDS] (default 60); GREENMPS_FUZZ_DIR sets the work folder
# (default build/fuzz); crashes are saved there as crash-*.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
scripts/install-deps.sh
dir=${GREENMPS_FUZZ_DIR:-build/fuzz}
mkdir -p "$dir/corpus" "$dir/obj"
cxx=clang++-14
# toml++ is compiled in (header-only) so that its parser is instrumented too. NDEBUG and
# -fno-sanitize=unreachable as in the shipped library: toml++ 3.3 assumes away "[[=",
# "[[[1]]]" (upstream marzer/tomlplusplus#301) and U+FC6E..U+FEFE where whitespace is
# expected; the loader's pre-scan (toml_reader.cpp) refuses both before the parser sees
# them (tests/bad-cases/toml-header-*.toml, toml-unicode-fefd.toml; docs/reliability.md).
flags=(-std=c++20 -O1 -g -DNDEBUG -fno-omit-frame-pointer
       -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize=unreachable
       -fno-sanitize-recover=undefined
       -DTOML_HEADER_ONLY=1 -DTOML_SHARED_LIB=0 -Isrc)
sources=(src/case/case_checks.cpp src/case/case_loader.cpp src/case/toml_reader.cpp src/case/overrides.cpp
         src/case/case_writer.cpp src/case/green_water.cpp tests/fuzz/fuzz_case_loader.cpp)
objects=()
pids=()
for s in "${sources[@]}"; do
  o="$dir/obj/$(basename "${s%.cpp}").o"
  if [ ! -f "$o" ] || [ "$s" -nt "$o" ] || [ -n "$(find src -name '*.hpp' -newer "$o")" ]; then
    "$cxx" "${flags[@]}" -c "$s" -o "$o" &  # compiled side by side, one per core
    pids+=($!)
    if [ ${#pids[@]} -ge "$(nproc)" ]; then
      wait "${pids[0]}"
      pids=("${pids[@]:1}")
    fi
  fi
  objects+=("$o")
done
for p in "${pids[@]}"; do
  wait "$p"
done
"$cxx" -fsanitize=fuzzer,address,undefined "${objects[@]}" -o "$dir/fuzz_case_loader"
cp cases/*.toml cases/green-water/*.toml tests/bad-cases/*.toml tests/fuzz/seeds/*.toml "$dir/corpus/"
echo "fuzz: $seconds s on the case loader, corpus $(ls "$dir/corpus" | wc -l) files"
set +e
"$dir/fuzz_case_loader" -max_total_time="$seconds" -max_len=65536 -timeout=10 \
  -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$dir/" "$dir/corpus" \
  >"$dir/fuzz.log" 2>&1
status=$?
set -e
grep -v -E '^#[0-9]+\s+(NEW|REDUCE|pulse)' "$dir/fuzz.log" | tail -n 40
if [ "$status" -ne 0 ]; then
  # The tail above may start inside a long report: repeat its first line, and show the input
  # (printable, first 60 lines), so that a CI log alone is enough to reproduce the failure.
  grep -m 3 -E 'case as run|runtime error|ERROR: AddressSanitizer|terminate called|uncaught' \
    "$dir/fuzz.log" >&2 || true
  for crash in "$dir"/crash-* "$dir"/timeout-* "$dir"/oom-*; do
    [ -f "$crash" ] || continue
    echo "== $crash (cat -v, first 60 lines) ==" >&2
    head -n 60 "$crash" | cat -v >&2
  done
  echo "fuzz: FAILED (exit $status); reproduce with $dir/fuzz_case_loader $dir/crash-*" >&2
  exit 1
fi
echo "fuzz: no crash in $seconds s"
