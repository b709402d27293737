#!/usr/bin/env bash
# emu-gigaeye (issue #22, docs/tile-link.md): the 49-camera hemisphere as 7 emulated cluster
# boards of 7 cameras and one concentrator, each the unchanged camheadd, on loopback (a Unix
# socket). Builds the source LUT and its 7-board partition with camhead-lut, starts the
# concentrator and the clusters, and writes the assembled panoramas to OUT/pano.
#
#   bsp/emu-gigaeye/run.sh [WIDTHxHEIGHT [FRAMES]]      (default 256x128, 10 frames)
#   SNAPSHOT=N: a PNG every N panoramas (and the last) instead of every one
#   AE=cluster: exposure control across boards (docs/tile-link.md): the clusters --ae cluster,
#             the concentrator --ae global over all 49 cameras; AE=global: each cluster's own
#             --ae global over its 7 cameras (the seams of one exposure per board); default: every
#             board at the fixed 10 ms. With AE set, each board's exposure per frame is printed.
#   GOLDEN=1: emulated sensor noise off on every cluster (its stream is seeded by the board slot,
#             so it is not the one a single board would draw), each cluster writes the camera
#             frames of the last frame (OUT/raw<c>, raw:DIR), and build/tests/cluster/gigaeye_golden
#             compares the last panorama byte for byte with the single-board golden stitch of the
#             unpartitioned LUT over those 49 frames (its exit code is the script's). The dump
#             makes that frame slow: the concentrator runs from a copy of its board file with
#             late_min_s 120 (OUT/concentrator-golden) so it is not judged late.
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
CONC_BOARD=$ROOT/bsp/emu-gigaeye/concentrator
if [ "${GOLDEN:-0}" = 1 ]; then
    CONC_BOARD=$OUT/concentrator-golden
    mkdir -p "$CONC_BOARD"
    python3 - "$ROOT/bsp/emu-gigaeye/concentrator/board.json" "$CONC_BOARD/board.json" "$OUT/partition" <<'PY'
import json, os, sys
board = json.load(open(sys.argv[1]))
board["rig"] = os.path.normpath(os.path.join(os.path.dirname(sys.argv[1]), board["rig"]))
board["link"]["partition"] = sys.argv[3]
board["link"]["late_min_s"] = 120
json.dump(board, open(sys.argv[2], "w"), indent=2)
PY
fi
CONC_AE=()
CLUSTER_AE=()
case "${AE:-}" in
    "") ;;
    cluster) CONC_AE=(--ae global); CLUSTER_AE=(--ae cluster) ;;
    global) CLUSTER_AE=(--ae global) ;;
    *) echo "AE=$AE: cluster or global" >&2; exit 2 ;;
esac
"$BUILD/firmware/app/camheadd" --board "$CONC_BOARD" --tile-link "$LINK" "${CONC_AE[@]}" \
    --frames "$FRAMES" --output "png:$OUT/pano" --snapshot-every "${SNAPSHOT:-1}" --stats-json "$OUT/concentrator.json" \
    > "$OUT/concentrator.log" 2>&1 &
CONC=$!
PIDS=()
GOLDEN_DIRS=()
for c in 0 1 2 3 4 5 6; do
    EXTRA=()
    if [ "${GOLDEN:-0}" = 1 ]; then
        rm -rf "$OUT/raw$c"
        EXTRA=(--no-noise --snapshot-every "$FRAMES" --output "raw:$OUT/raw$c")
        GOLDEN_DIRS+=("$OUT/raw$c/$(printf frame-%06d "$FRAMES")")
    fi
    # The clusters' own panoramas are not used: the smallest the streamer makes.
    "$BUILD/firmware/app/camheadd" --board "$ROOT/bsp/emu-gigaeye/cluster$c" --tile-link "$LINK" \
        --scene "$SCENE" --frames "$FRAMES" --size 32x16 --stats-json "$OUT/cluster$c.json" "${CLUSTER_AE[@]}" "${EXTRA[@]}" \
        > "$OUT/cluster$c.log" 2>&1 &
    PIDS+=($!)
done
status=0
wait "$CONC" || status=$?
for p in "${PIDS[@]}"; do wait "$p" || true; done
sed -n '/^Assembled/,$p' "$OUT/concentrator.log"
echo "panoramas in $OUT/pano (concentrator exit $status)"
if [ -n "${AE:-}" ]; then
    python3 - "$OUT" <<'PY'
import json, sys
out = sys.argv[1]
for c in range(7):
    try:
        doc = json.load(open(f"{out}/cluster{c}.json"))
    except (OSError, ValueError):
        print(f"  cluster {c}: no statistics")
        continue
    cams = doc["series"]["cameras"]
    series = cams[0]["exposure_us"]
    agree = all(cam["exposure_us"] == series for cam in cams)
    print(f"  cluster {c}: exposure (us) of camera 0 after each frame: " + " ".join(f"{e:.1f}" for e in series) +
          ("" if agree else " (its cameras differ)"))
PY
fi
if [ "${GOLDEN:-0}" = 1 ] && [ "$status" = 0 ]; then
    "$BUILD/tests/cluster/gigaeye_golden" --lut "$OUT/hemi.lut" \
        --panorama "$OUT/pano/$(printf panorama-%04d.png "$FRAMES")" "${GOLDEN_DIRS[@]}" || status=$?
fi
exit "$status"
