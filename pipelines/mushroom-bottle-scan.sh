#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# gst-laser3d: the application of 000 — locate the buds of a Pleurotus eryngii bottle for the
# thinning robot. A bottle with buds is scanned on the conveyor by two cameras on opposite
# sides (000 shortage 2: a bud hides the line behind it from one camera), the clouds are merged,
# resampled into a height map, and laser3d-bud-tops lists the bud tops (position and height in
# the scan frame, mm) and marks them on a picture.
#
# Usage:   ./pipelines/mushroom-bottle-scan.sh [OUTDIR]     (inside `meson devenv -C build -w .`)
# Writes:  OUTDIR/scan.ply, OUTDIR/scan-map.png/.yaml (height map), OUTDIR/bud-tops.csv,
#          OUTDIR/bud-tops.png (the map with the tops marked)
# Env:     as conveyor-scan.sh (CAMERAS="left right", with DEVICE "left", MODEL=plane, SPEED=20, FRAMES=160, PIXEL=0.5,
#          CALIB=dir); BUDS="--radius 5 --prominence 1.5" options of laser3d-bud-tops
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
OUT=${1:-.}
. "$here/common.sh"
# one real camera (DEVICE): one side; conveyor-scan.sh checks the camera before writing anything
default_cameras="left right"
[ -z "${DEVICE:-}" ] || default_cameras=left
# the bottle preset stands at (0, -50) mm with a 40 mm radius: map it with a margin
PRESET=bottle CAMERAS=${CAMERAS:-$default_cameras} SPEED=${SPEED:-20} FRAMES=${FRAMES:-160} \
  EXTENT=${EXTENT:--60 60 -110 10} PIXEL=${PIXEL:-0.5} "$here/conveyor-scan.sh" "$OUT"
# shellcheck disable=SC2086
laser3d-bud-tops --map "$OUT/scan-map.png" --grid "$OUT/scan-map.yaml" ${BUDS:-} \
  --csv "$OUT/bud-tops.csv" --picture "$OUT/bud-tops.png"
echo ">> wrote $OUT/bud-tops.csv and $OUT/bud-tops.png"
