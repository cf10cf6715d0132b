#!/usr/bin/env python3
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
"""Licence headers: every C/C++, meson, shell and python source file of the project starts
with an SPDX identifier and the copyright line (README.md, meson.build: LGPL-2.1-or-later).

  tools/dev/spdx.py [ROOT]          add the two lines where they are missing (after a #! line)
  tools/dev/spdx.py --check [ROOT]  list the files without them; exit 1 if there are any

ROOT defaults to the source root (this file's ../..). Build directories (any directory holding
meson-private/), .git and the fuzz corpus are skipped.
"""
import argparse
import os
import sys

SPDX = "SPDX-License-Identifier: LGPL-2.1-or-later"
COPYRIGHT = "Copyright (C) 2026 The gst-laser3d authors"
# How far down the identifier may be and still count (after a #! line, an encoding line).
HEAD_LINES = 5


def comment_style(path):
    """'//', '/*', '#' or None (not a source file of ours)."""
    name = os.path.basename(path)
    if name in ("meson.build", "meson_options.txt"):
        return "#"
    ext = os.path.splitext(name)[1]
    if ext in (".cpp", ".h", ".hpp", ".cc"):
        return "//"
    if ext == ".c":
        return "/*"
    if ext in (".sh", ".py"):
        return "#"
    if ext == "":
        try:
            with open(path, "rb") as f:
                first = f.readline()
        except OSError:
            return None
        if first.startswith(b"#!") and any(s in first for s in (b"sh", b"python")):
            return "#"
    return None


def source_files(root):
    for dirpath, dirnames, filenames in os.walk(root):
        rel = os.path.relpath(dirpath, root)
        dirnames[:] = sorted(
            d for d in dirnames
            if d != ".git" and not os.path.isdir(os.path.join(dirpath, d, "meson-private"))
            and os.path.join(rel, d) != os.path.join("tests", "fuzz", "corpus"))
        for name in sorted(filenames):
            path = os.path.join(dirpath, name)
            style = comment_style(path)
            if style and not os.path.islink(path):
                yield path, style


def has_header(lines):
    return any(SPDX in line for line in lines[:HEAD_LINES])


def header(style):
    if style == "/*":
        return [f"/* {SPDX} */\n", f"/* {COPYRIGHT} */\n"]
    return [f"{style} {SPDX}\n", f"{style} {COPYRIGHT}\n"]


def add_header(path, style, lines):
    at = 1 if lines and lines[0].startswith("#!") else 0
    new = lines[:at] + header(style) + lines[at:]
    tmp = path + ".spdx-tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.writelines(new)
    os.chmod(tmp, os.stat(path).st_mode)
    os.replace(tmp, path)  # atomically: an interrupted run leaves every file whole


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only list files without the header")
    parser.add_argument("root", nargs="?",
                        default=os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
    args = parser.parse_args()
    if not os.path.isfile(os.path.join(args.root, "meson.build")):
        print(f"spdx.py: {args.root} is not the source root (no meson.build)", file=sys.stderr)
        return 2
    missing, checked = [], 0
    for path, style in source_files(args.root):
        checked += 1
        with open(path, encoding="utf-8") as f:
            lines = f.readlines()
        if has_header(lines):
            continue
        missing.append(os.path.relpath(path, args.root))
        if not args.check:
            add_header(path, style, lines)
    if args.check:
        for m in missing:
            print(f"{m}: no '{SPDX}' in its first {HEAD_LINES} lines")
        print(f"spdx.py: {checked} source files, {len(missing)} without the licence header")
        return 1 if missing else 0
    print(f"spdx.py: {checked} source files, header added to {len(missing)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
