#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# Checks that the PLY files pointcloudsink writes open in Open3D, CloudCompare and MeshLab.
# Not part of CI (the three viewers are large); run by hand after changing the PLY writer:
#   sudo apt-get install python3-open3d cloudcompare meshlab xvfb xauth
#   tools/check-ply-readers.sh file.ply [more.ply ...]
# Prints the point count each reader found and the first point; all must agree.
set -euo pipefail
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for ply in "$@"; do
  echo "== $ply"
  /usr/bin/python3 -c "
import sys, open3d as o3d, numpy as np
p = np.asarray(o3d.io.read_point_cloud(sys.argv[1]).points)
print('open3d      ', len(p), p[0].tolist() if len(p) else None)" "$ply"
  cp "$ply" "$work/in.ply"
  (cd "$work" && xvfb-run -a CloudCompare -SILENT -AUTO_SAVE OFF -O in.ply -C_EXPORT_FMT ASC \
      -SAVE_CLOUDS FILE cc.asc >/dev/null 2>&1)
  echo "cloudcompare $(wc -l < "$work/cc.asc") $(head -1 "$work/cc.asc")"
  xvfb-run -a meshlabserver -i "$work/in.ply" -o "$work/ml.xyz" >/dev/null 2>&1
  echo "meshlab      $(wc -l < "$work/ml.xyz") $(head -1 "$work/ml.xyz")"
done
