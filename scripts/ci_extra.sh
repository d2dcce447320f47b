#!/usr/bin/env bash
# CI beyond the README's test command (issue 8, point 5):
#   1. the whole test suite built with clang, AddressSanitizer + UndefinedBehaviorSanitizer
#      (CMakePresets.json "sanitize", build-sanitize/), run with ctest;
#   2. the scene loader's libFuzzer target (tests/fuzz/scene_fuzz, from the same build: the
#      libraries are instrumented for libFuzzer too) run for a bounded time over configs/*.json
#      and tests/bad_scenes/*.json; a crash, a sanitizer report, an exception other than
#      ConfigError or a hang fails the script, leaving the input in build-sanitize/fuzz/artifacts/.
# Expects the packages of scripts/setup.sh (CI runs it first); installs clang and its runtime
# libraries (libFuzzer, sanitizers) with apt-get when missing.
#   scripts/ci_extra.sh                       both
#   FUZZ_SECONDS=300 scripts/ci_extra.sh      fuzz longer (default 60)
#   scripts/ci_extra.sh --sanitize | --fuzz   one of them
set -euo pipefail
cd "$(dirname "$0")/.."

what="${1:-all}"
fuzz_seconds="${FUZZ_SECONDS:-60}"
jobs=2  # the development machine has 2 cores, shared

packages=(clang libclang-rt-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "ci_extra: installing ${missing[*]}" >&2
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
fi

# One build serves both parts.
echo "ci_extra: sanitize build (build-sanitize/)" >&2
cmake --preset sanitize >/dev/null
cmake --build --preset sanitize -j "$jobs"

if [ "$what" = all ] || [ "$what" = --sanitize ]; then
  # The glTF-Validator test looks for the validator in its build folder: share the one that
  # scripts/setup.sh installs into build/node.
  if [ ! -e build-sanitize/node ] && [ -d build/node ]; then ln -s ../build/node build-sanitize/node; fi
  # ASAN_OPTIONS (leak detection on: the suite is leak-free) and UBSAN_OPTIONS: the test preset.
  ctest --preset sanitize -j "$jobs"
fi

if [ "$what" = all ] || [ "$what" = --fuzz ]; then
  echo "ci_extra: fuzzing the scene loader for ${fuzz_seconds} s" >&2
  # libFuzzer writes what it finds into the first folder: keep the seeds apart, in the build.
  f=build-sanitize/fuzz
  rm -rf "$f/seeds"
  mkdir -p "$f/seeds" "$f/corpus" "$f/artifacts"
  cp configs/*.json tests/bad_scenes/*.json "$f/seeds/"
  ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=1" \
  UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
    build-sanitize/tests/fuzz/scene_fuzz -max_total_time="$fuzz_seconds" -timeout=30 \
      -rss_limit_mb=2048 -print_final_stats=1 -dict=tests/fuzz/scene.dict \
      -artifact_prefix="$f/artifacts/" "$f/corpus" "$f/seeds"
fi
