# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# Sourced by the rig tests (test_rig_*.sh) after common.sh.
#
# What every rig test needs: the synthetic rig camera, the preview elements, the launcher.
need_plugins laserscene
need_elements rigscenesrc rtpvrawpay rtpvrawdepay rtpbin funnel
command -v laser3d-rig >/dev/null || fail "laser3d-rig is not on PATH"

# start_rig_host ARGS...: laser3d-rig host on free loopback ports (rig_ports.py) with ARGS, its
# output in $work/host.out and $work/host.err, returning once it serves its clock. Sets
# control clock files preview (the ports), common (the boards' port options) and host (its PID).
# Ports are chosen free and released, so a test running beside may take one before the host binds
# it: the host then says so in one line ("in use") and exits, and the ports are chosen again.
start_rig_host() {
  local attempt
  for attempt in 1 2 3; do
    read -r control clock files preview < <(python3 "$(dirname "${BASH_SOURCE[0]}")/rig_ports.py")
    common=(--control-port "$control" --clock-port "$clock" --file-port "$files")
    laser3d-rig host "${common[@]}" --preview-port "$preview" "$@" \
      >"$work/host.out" 2>"$work/host.err" &
    host=$!
    pids+=("$host")
    while kill -0 "$host" 2>/dev/null && ! grep -q "clock on port" "$work/host.out"; do sleep 0.05; done
    grep -q "clock on port" "$work/host.out" && return 0
    grep -Eqi "in use" "$work/host.err" || fail "host did not start: $(cat "$work/host.err")"
    echo "ports taken (attempt $attempt): $(cat "$work/host.err")"
  done
  fail "no free ports for the host in 3 attempts: $(cat "$work/host.err")"
}
