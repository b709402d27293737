#!/usr/bin/env bash
# emu-gigaeye (issue #22, docs/tile-link.md): the 49-camera hemisphere as 7 emulated cluster
# boards of 7 cameras and one concentrator, each the unchanged camheadd, on loopback (a Unix
# socket). Builds the source LUT and its 7-board partition with camhead-lut, starts the
# concentrator and the clusters, and writes the assembled panoramas to OUT/pano.
#
#   bsp/emu-gigaeye/run.sh [WIDTHxHEIGHT [FRAMES]]      (default 256x128, 10 frames)
#   SNAPSHOT=N: a PNG every N panoramas (and the last) instead of every one
#
# Needs build/firmware/app/camheadd and build/tools/lut/camhead-lut. OUT is
# out/emu-gigaeye (the boards' link.partition points there); each board's log is OUT/<board>.log,
# the concentrator's statistics OUT/concentrator.json ("tile_link": per-link bandwidth, assembly
# latency in frames, losses).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
SIZE=${1:-256x128}
FRAMES=${2:-10}
W=${SIZE%x*}
H=${SIZE#*x}
BUILD=${CAMHEAD_BUILD:-$ROOT/build}
OUT=$ROOT/out/emu-gigaeye
SCENE=${SCENE:-$ROOT/../shared/data/scenes/pannellum_examplepano.jpg}
LINK=${LINK:-unix:/tmp/camhead-gigaeye-$$.sock}
mkdir -p "$OUT"
rm -rf "$OUT/pano" && mkdir -p "$OUT/pano"
"$BUILD/tools/lut/camhead-lut" build --rig "$ROOT/bsp/rigs/hemisphere49-vga.json" --projection equirect \
    --width "$W" --height "$H" --lat-range auto --blend feather --max-cameras 2 --out "$OUT/hemi.lut"
"$BUILD/tools/lut/camhead-lut" partition --rig "$ROOT/bsp/rigs/hemisphere49-vga.json" --lut "$OUT/hemi.lut" \
    --boards 7 --out "$OUT/partition" > "$OUT/partition.log"
"$BUILD/firmware/app/camheadd" --board "$ROOT/bsp/emu-gigaeye/concentrator" --tile-link "$LINK" \
    --frames "$FRAMES" --output "png:$OUT/pano" --snapshot-every "${SNAPSHOT:-1}" --stats-json "$OUT/concentrator.json" \
    > "$OUT/concentrator.log" 2>&1 &
CONC=$!
PIDS=()
for c in 0 1 2 3 4 5 6; do
    # The clusters' own panoramas are not used: the smallest the streamer makes.
    "$BUILD/firmware/app/camheadd" --board "$ROOT/bsp/emu-gigaeye/cluster$c" --tile-link "$LINK" \
        --scene "$SCENE" --frames "$FRAMES" --size 32x16 --stats-json "$OUT/cluster$c.json" \
        > "$OUT/cluster$c.log" 2>&1 &
    PIDS+=($!)
done
status=0
wait "$CONC" || status=$?
for p in "${PIDS[@]}"; do wait "$p" || true; done
sed -n '/^Assembled/,$p' "$OUT/concentrator.log"
echo "panoramas in $OUT/pano (concentrator exit $status)"
exit "$status"
