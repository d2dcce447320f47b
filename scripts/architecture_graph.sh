#!/bin/bash
# Regenerates docs/architecture.dot and docs/architecture.svg, the picture of the layers in
# docs/architecture.md: CMake's --graphviz output over blobflow's own targets (solid arrows are
# PUBLIC links, dotted ones PRIVATE), drawn with Graphviz's `dot` (`apt-get install graphviz`;
# neither the build nor the tests need it). Run it after changing a target or a link.
set -euo pipefail
cd "$(dirname "$0")/.."

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/CMakeGraphVizOptions.cmake" <<'OPTIONS'
set(GRAPHVIZ_GRAPH_NAME "blobflow")
set(GRAPHVIZ_EXTERNAL_LIBS FALSE)
set(GRAPHVIZ_GENERATE_PER_TARGET FALSE)
set(GRAPHVIZ_GENERATE_DEPENDERS FALSE)
# The warnings flags, and the every-layer target that only the tests and fuzzers link.
set(GRAPHVIZ_IGNORE_TARGETS "^blobflow_warnings$" "^blobflow_pipeline$")
OPTIONS
cmake -S . -B "$tmp" -G Ninja -DBUILD_TESTING=OFF --graphviz="$tmp/blobflow.dot" >/dev/null
cp "$tmp/blobflow.dot" docs/architecture.dot
dot -Tsvg docs/architecture.dot -o docs/architecture.svg
