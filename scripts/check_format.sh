#!/usr/bin/env bash
# The C++ sources laid out as .clang-format says (Debian 12's clang-format 14): CI fails naming
# each line that is not.
#   scripts/check_format.sh         check every tracked .cpp and .h (CI, .ci/run)
#   scripts/check_format.sh --fix   reformat them in place
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v clang-format >/dev/null; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "check_format: installing clang-format" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq clang-format >/dev/null
fi
mapfile -t files < <(git ls-files '*.cpp' '*.h')
if [ "${1:-}" = --fix ]; then
  clang-format -i --style=file "${files[@]}"
else
  clang-format --dry-run --Werror --style=file "${files[@]}"
  echo "check_format: ${#files[@]} files as .clang-format lays them out" >&2
fi
