#!/usr/bin/env bash
# CI beyond the README's test command:
#   1. the whole test suite built with clang, AddressSanitizer + UndefinedBehaviorSanitizer
#      (CMakePresets.json "sanitize", build-sanitize/), run with ctest, less the Slurm job array;
#   2. the scene loader's libFuzzer target (tests/fuzz/scene_fuzz, from the same build: the
#      libraries are instrumented for libFuzzer too) run for a bounded time over configs/*.json
#      and tests/bad_scenes/*.json; a crash, a sanitizer report, an exception other than
#      ConfigError or a hang fails the script, leaving the input in build-sanitize/fuzz/artifacts/;
#   3. the cache readers' libFuzzer target (tests/fuzz/cache_fuzz: the .vdb structure check, the
#      mesh caches, the state sidecars, the manifest, the frame records, the glTF parts) for a bounded time over
#      seeds made from a real small cache; the same rules, artifacts in build-sanitize/fuzz-cache/.
# Expects the packages of `scripts/setup.sh --test` (CI runs it first); installs clang and its
# runtime libraries (libFuzzer, sanitizers) with apt-get when missing. BLOBFLOW_WERROR=ON (CI):
# the project's warnings are errors in this build too.
#   scripts/ci_extra.sh                       both
#   FUZZ_SECONDS=300 scripts/ci_extra.sh      fuzz the scene loader longer (default 60)
#   CACHE_FUZZ_SECONDS=300 scripts/ci_extra.sh   and the cache readers (default 30)
#   scripts/ci_extra.sh --sanitize | --fuzz   one of them
set -euo pipefail
cd "$(dirname "$0")/.."

what="${1:-all}"
fuzz_seconds="${FUZZ_SECONDS:-60}"
cache_fuzz_seconds="${CACHE_FUZZ_SECONDS:-30}"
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
werror=()
[ -z "${BLOBFLOW_WERROR:-}" ] || werror=(-DBLOBFLOW_WERROR="$BLOBFLOW_WERROR")
cmake --preset sanitize "${werror[@]}" >/dev/null
cmake --build --preset sanitize -j "$jobs"

if [ "$what" = all ] || [ "$what" = --sanitize ]; then
  # The glTF-Validator test looks for the validator in its build folder: share the one that
  # scripts/setup.sh installs into build/node.
  if [ ! -e build-sanitize/node ] && [ -d build/node ]; then ln -s ../build/node build-sanitize/node; fi
  # ASAN_OPTIONS (leak detection on: the suite is leak-free) and UBSAN_OPTIONS: the test preset.
  # The preset leaves out the Slurm job array (label slurm): it runs the default shot four
  # times through the scheduler, the same code paths as the other end-to-end tests, in about
  # 4 min under the sanitizer; the optimized suite runs it.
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

  echo "ci_extra: fuzzing the cache readers for ${cache_fuzz_seconds} s" >&2
  c=build-sanitize/fuzz-cache
  rm -rf "$c/seeds" "$c/cache" "$c/farm"
  mkdir -p "$c/seeds" "$c/corpus" "$c/artifacts"
  # Seeds from a real small cache (one frame of the demo at preview quality), each file behind
  # the byte that picks its reader (tests/fuzz/cache_fuzz.cpp).
  build-sanitize/blobflow run configs/merge_demo.json --out "$c/cache" --quality preview \
    --frames 1 --quiet
  seed() { { printf "\\$(printf %03o "$1")"; cat "$2"; } >"$c/seeds/$3"; }
  for v in "$c"/cache/*.vdb; do seed 0 "$v" "vdb-$(basename "$v")"; done
  for m in "$c"/cache/*_mesh.*.ply; do seed 1 "$m" "ply-$(basename "$m")"; done
  printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\ng part\nf 1//1 2//1 3//1\n' >"$c/obj.txt"
  seed 2 "$c/obj.txt" obj
  seed 3 "$c/cache/blobflow.json" state-like  # JSON to start from: there is no sidecar here
  seed 4 "$c/cache/blobflow.json" manifest
  for r in "$c"/cache/*.record.json; do seed 5 "$r" "record-$(basename "$r")"; done
  # A farm task's glTF part: the same frame as a one-task job array writes it.
  build-sanitize/blobflow run configs/merge_demo.json --out "$c/farm" --quality preview \
    --frames 1 --shard 1/1 --quiet
  for p in "$c"/farm/*.part; do seed 6 "$p" "part-$(basename "$p")"; done
  ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=1" \
  UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
    build-sanitize/tests/fuzz/cache_fuzz -max_total_time="$cache_fuzz_seconds" -timeout=30 \
      -rss_limit_mb=2048 -malloc_limit_mb=512 -print_final_stats=1 \
      -artifact_prefix="$c/artifacts/" "$c/corpus" "$c/seeds"
fi
