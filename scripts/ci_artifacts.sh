#!/usr/bin/env bash
# Keeps what a reviewer of CI wants to watch: the default scene at its preview quality as a movie
# (framed on its subject, the anemone), a contact sheet, and the offline web viewer of its caches
# (open viewer/index.html in a browser; it needs no network).
#   scripts/ci_artifacts.sh DIR     writes DIR/stomphia_escape.mp4, DIR/sheet.png, DIR/viewer/
# Expects a build of `scripts/setup.sh --test` in build/ (ffmpeg, the web viewer). .ci/run calls
# it when BLOBFLOW_ARTIFACTS is set.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/ci_artifacts.sh DIR}
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
build/blobflow run configs/stomphia_escape.json --out "$work/cache" --quiet
build/blobflow preview "$work/cache" --movie "$out/stomphia_escape.mp4" --width 640 --height 480 --quiet
build/blobflow preview "$work/cache" --sheet --frames 1-228 --width 160 --height 120 --samples 1 \
  --png "$out/sheet.png" --quiet
build/blobflow view "$work/cache" --out "$out/viewer" --quiet
echo "ci_artifacts: the movie, the sheet and the viewer are in $out" >&2
