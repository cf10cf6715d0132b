#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# The rig launcher against bad input (issue 10, docs/rig.md "Protocol"):
# - a board told to join a host name that does not resolve stops with one line naming it and a
#   non-zero status (never a board waiting for ever, never a fall-back);
# - a host whose control port is taken stops with one line saying "in use", non-zero;
# - a board sent a capture id it has already served, and malformed datagrams, on its command
#   port while it captures, and a capture an hour ahead (at most 10 s): each is counted and
#   ignored, and every capture the host commanded
#   is still complete (the board's PGM and sidecar in every capture folder);
# - hostile file streams at the host (over-size header, a file already received, a cut 33 MiB
#   stream) are refused and leave no file; a slow stream is invisible under its final name until
#   it is whole (a hidden temporary meanwhile), and no temporary is left at the end.
set -euo pipefail
. "$(dirname "$0")/common.sh"
. "$(dirname "$0")/rig_common.sh"

# 1. unknown host
status=0
timeout 60 laser3d-rig board --name u0 --camera 0 --host no-such-host.invalid --size 64x48 \
  >"$work/unknown.out" 2>"$work/unknown.err" || status=$?
[ "$status" != 0 ] && [ "$status" != 124 ] || fail "board with an unknown host: status $status"
[ "$(wc -l <"$work/unknown.err")" = 1 ] || fail "unknown host: not one line: $(cat "$work/unknown.err")"
grep -q "no-such-host.invalid" "$work/unknown.err" || fail "unknown host not named: $(cat "$work/unknown.err")"
echo "unknown host: $(cat "$work/unknown.err")"

# 2. the host's control port in use (held by another socket for the whole attempt)
read -r taken _ < <(python3 "$(dirname "$0")/rig_ports.py")
python3 -c '
import socket, sys, time
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("0.0.0.0", int(sys.argv[1])))
print("held", flush=True); time.sleep(60)' "$taken" >"$work/holder.out" &
holder=$!
pids+=("$holder")
while ! grep -q held "$work/holder.out"; do kill -0 "$holder" || fail "port holder died"; sleep 0.05; done
status=0
timeout 60 laser3d-rig host --control-port "$taken" --output "$work/none" --captures 1 \
  >"$work/inuse.out" 2>"$work/inuse.err" || status=$?
kill "$holder" 2>/dev/null || true
[ "$status" != 0 ] && [ "$status" != 124 ] || fail "host on a port in use: status $status"
[ "$(wc -l <"$work/inuse.err")" = 1 ] || fail "port in use: not one line: $(cat "$work/inuse.err")"
grep -qi "in use" "$work/inuse.err" || fail "port in use not said: $(cat "$work/inuse.err")"
grep -q "$taken" "$work/inuse.err" || fail "port in use: port $taken not named: $(cat "$work/inuse.err")"
echo "port in use: $(cat "$work/inuse.err")"

# the test's own Python without the sanitizer runtime common.sh preloads for our programs: it
# is not ours, and starts seconds slower with it (the host would end before the streams came)
nosan() { env -u LD_PRELOAD "$@"; }

# 3. a repeated capture id and malformed datagrams sent to a capturing board
out=$work/captures
captures=40
start_rig_host --preview-size 80x60 --output "$out" --captures $captures --interval-ms 150 \
  --boards 1 --start-after 0.5 --linger 30 --report "$work/report.json"
laser3d-rig board --name r0 --camera 0 "${common[@]}" --preview-port "$preview" \
  --preview-size 80x60 --size 64x48 --fps 30 >"$work/b0.out" 2>"$work/b0.err" &
board=$!
pids+=("$board")
wait_for "$work/b0.err" "commands on UDP port" "$board" 30
port=$(sed -n 's/.*commands on UDP port \([0-9]*\).*/\1/p' "$work/b0.err" | head -1)
while [ ! -e "$out/000002/cam0.json" ]; do
  kill -0 "$host" 2>/dev/null || fail "host ended before capture 2: $(cat "$work/host.err")"
  sleep 0.05
done
# capture 1 again (its own T: served already), 6 datagrams that are not board commands, and a
# capture an hour ahead
t1=$(nosan python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["t_ns"])' "$out/000001/cam0.json")
nosan python3 - "$port" "$t1" <<'PYEOF'
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
port, t1 = int(sys.argv[1]), sys.argv[2]
for m in [b"L3DRIG/1 CAPTURE id=1 t=" + t1.encode(), b"", b"\xff" * 3000, b"L3DRIG/1 CAPTURE id=0 t=5",
          b"L3DRIG/1 CAPTURE id=2 t=05", b"L3DRIG/1 HELLO board=x camera=0 port=1 ready=1",
          b"L3DRIG/1 CAPTURE id=9 t=1 t=2",
          # valid, but an hour ahead: refused (the trigger serves in order; it would hold back
          # every later capture)
          b"L3DRIG/1 CAPTURE id=99 t=%d" % (int(t1) + 3600 * 10**9)]:
    s.sendto(m, ("127.0.0.1", port))
PYEOF
# Hostile and slow file streams to the host's file port (here, where the sanitizer build runs
# them too): a size over the bound (refused at the header), a file already received (never
# replaced), a stream cut after 1000 of 33 MiB (removed), and a slow one: half of a file, a
# pause, the rest. While it is half sent the final name must not exist (only a hidden
# temporary); at the end it holds exactly the bytes sent, and no temporary is left.
nosan python3 - "$files" "$out/000001" <<'PYEOF' || { tail -n 20 "$work/host.err"; fail "file streams"; }
import os, socket, sys, time
port, folder = int(sys.argv[1]), sys.argv[2]
def stream(data):
    s = socket.create_connection(("127.0.0.1", port))
    s.sendall(data)
    s.close()
stream(b"L3DRIG/1 FILE id=1 name=cam0.pgm size=268435456\n")
stream(b"L3DRIG/1 FILE id=1 name=cam0.json size=10\n0123456789")
stream(b"L3DRIG/1 FILE id=1 name=cam0.png size=34603008\n" + b"\x89PNG" * 250)
body = bytes(range(256)) * 400                                   # 102400 bytes: two chunks
s = socket.create_connection(("127.0.0.1", port))
s.sendall(b"L3DRIG/1 FILE id=1 name=cam0.slow.pgm size=%d\n" % len(body) + body[:70000])
final = os.path.join(folder, "cam0.slow.pgm")
for _ in range(200):                                             # the temporary appears: 10 s
    hidden = [n for n in os.listdir(folder) if n.startswith(".cam0.slow.pgm")]
    if hidden: break
    time.sleep(0.05)
assert hidden, ("no hidden temporary while the stream is half sent", os.listdir(folder))
assert not os.path.exists(final), "the final name exists before the stream ended"
time.sleep(0.3)
assert not os.path.exists(final), "the final name exists before the stream ended"
s.sendall(body[70000:])
s.close()
for _ in range(200):
    if os.path.exists(final): break
    time.sleep(0.05)
assert open(final, "rb").read() == body, "the slow file is not the bytes sent"
print("slow stream: hidden temporary %s while half sent, then the whole file" % hidden[0])
PYEOF
wait_for "$work/host.err" "cam0.png: truncated (1000 of 34603008 bytes)" "$host" 30
wait_for "$work/host.err" "capture 1 cam0.json already received" "$host" 30
wait_for "$work/host.err" "file cam0.pgm of 268435456 bytes (at most 34603008)" "$host" 30
[ ! -e "$out/000001/cam0.png" ] || fail "a truncated stream left $out/000001/cam0.png"

status=0
wait "$host" || status=$?
[ "$status" = 0 ] || fail "host exited with status $status: $(cat "$work/host.err")"
leftovers=$(find "$out" -name '.*' -type f)
[ -z "$leftovers" ] || fail "temporaries left in the capture folders: $leftovers"
wait_for "$work/b0.err" "capture id 1 repeated" "$board" 30
wait_for "$work/b0.err" "capture 99 commanded" "$board" 30
for ((i = 0; i < 600; i++)); do   # the 6 datagrams came before the host ended: at most 30 s
  [ "$(grep -c "command ignored" "$work/b0.err")" -ge 6 ] && break
  kill -0 "$board" 2>/dev/null || fail "board ended: $(cat "$work/b0.err")"; sleep 0.05
done
kill -TERM "$board"
status=0
wait "$board" || status=$?
summary=$(grep "captures served" "$work/b0.err" || true)
[ -n "$summary" ] || fail "board printed no summary (status $status): $(cat "$work/b0.err")"
echo "board: $summary"
python3 - "$summary" "$out" "$captures" <<'PYEOF'
import os, re, sys
summary, out, captures = sys.argv[1], sys.argv[2], int(sys.argv[3])
served = int(re.search(r"(\d+) captures served", summary).group(1))
repeated = int(re.search(r"(\d+) repeated ids", summary).group(1))
malformed = int(re.search(r"(\d+) malformed commands", summary).group(1))
assert repeated == 1, summary
assert malformed == 7, summary
assert served == captures, summary
for i in range(1, captures + 1):
    folder = os.path.join(out, "%06d" % i)
    names = sorted(n for n in os.listdir(folder) if not n.startswith("."))
    assert names == ["cam0.json", "cam0.pgm"] + (["cam0.slow.pgm"] if i == 1 else []), (folder, names)
    assert os.path.getsize(os.path.join(folder, "cam0.pgm")) == len(b"P5\n64 48\n255\n") + 64 * 48, folder
PYEOF
echo "PASS: unknown host and port in use are one-line errors; a repeated id, 6 malformed commands and a capture an hour ahead were counted and ignored, $captures of $captures captures whole"
