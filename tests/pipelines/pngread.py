# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
"""The pipelines tests' readers of what the tools write, in plain Python (no numpy or OpenCV
bindings in the test dependencies): PNG pictures and the height map's YAML side file.

read_png decodes the PNGs OpenCV and GStreamer's pngenc write: non-interlaced gray, gray+alpha,
RGB or RGBA at 8 or 16 bits, every filter type of the PNG specification (section 9)."""
import struct
import zlib

_CHANNELS = {0: 1, 2: 3, 4: 2, 6: 4}


def read_png(path):
    """-> (width, height, bit_depth, channels, rows); rows[y] is a bytearray of row y's samples
    with the filters undone (16-bit samples big-endian, as stored)."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    pos, idat, info = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            info = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    assert info is not None, f"{path}: no IHDR"
    w, h, depth, colour, _, _, interlace = info
    assert depth in (8, 16) and colour in _CHANNELS and interlace == 0, f"{path}: {info}"
    channels = _CHANNELS[colour]
    bpp = channels * depth // 8  # bytes per pixel: the filters' left neighbour distance
    raw, stride = zlib.decompress(idat), w * bpp
    rows, prev = [], bytearray(stride)
    for y in range(h):
        kind, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], (prev[i - bpp] if i >= bpp else 0)
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:  # Paeth: the neighbour nearest a + b - c, ties to a, then b
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return w, h, depth, channels, rows


def sample16(row, i):
    """Sample i of a 16-bit row from read_png."""
    return struct.unpack_from(">H", row, 2 * i)[0]


def read_map_yaml(path):
    """The height map's side file (key: value lines) as a dict of strings."""
    grid = {}
    for line in open(path):
        if ":" in line and not line.startswith(("%", "#")):
            key, value = line.split(":", 1)
            grid[key.strip()] = value.strip()
    return grid
