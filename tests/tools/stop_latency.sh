#!/usr/bin/env bash
# How long a stage takes to stop after SIGINT inside its first frame (README, "Figures").
#   tests/tools/stop_latency.sh SCENE.json COMMAND WHEN [BLOBFLOW]
# WHEN: DELAY_S, seconds after the frame started; or file:GLOB[+DELAY_S], that long after a file
# matching GLOB appears in the output folder (a write: 'file:*.ply.tmp.*'; the step after it:
# 'file:*_mesh.0001.ply+0.5').
#   e.g. for d in 0.3 2 4 6 10; do tests/tools/stop_latency.sh fine.json run $d; done
#        tests/tools/stop_latency.sh fine.json run 'file:*.vdb.tmp.*'
# Prints the latency (signal to exit), the exit code and the files left in the output folder.
set -u
scene=$1; cmd=$2; when=$3; blobflow=${4:-build/blobflow}
out=$(mktemp -d)/out
"$blobflow" "$cmd" "$scene" --out "$out" --quiet 2>"$out.err" &
pid=$!
# The manifest is written once every frame is posed, just before the first frame starts.
while [ ! -e "$out/blobflow.json" ] && kill -0 "$pid" 2>/dev/null; do sleep 0.01; done
delay=$when
if [ "${when#file:}" != "$when" ]; then
  pattern=${when#file:}; delay=0
  if [ "${pattern%+*}" != "$pattern" ]; then delay=${pattern##*+}; pattern=${pattern%+*}; fi
  shopt -s nullglob
  while kill -0 "$pid" 2>/dev/null; do
    matches=("$out"/$pattern)
    [ ${#matches[@]} -gt 0 ] && break
    sleep 0.005
  done
fi
sleep "$delay"
t0=$(date +%s.%N)
kill -INT "$pid" 2>/dev/null || echo "(the command had already ended)"
wait "$pid"; rc=$?
t1=$(date +%s.%N)
printf "%s, %s: stop latency %.3f s, exit %d, files: %s\n" "$cmd" "$when" \
  "$(echo "$t1 - $t0" | bc)" "$rc" "$(ls "$out" | tr '\n' ' ')"
rm -rf "$(dirname "$out")"
