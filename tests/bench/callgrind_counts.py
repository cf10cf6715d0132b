#!/usr/bin/env python3
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
"""The instruction counts docs/benchmarks.md quotes, enforced (issue 17, item 8).

Reads the table of the section "Instruction counts the suite enforces" of docs/benchmarks.md,
counts every row's variant with callgrind (deterministic on a given build and CPU: the same
count in every run) and fails when one is more than MARGIN above its figure (a kernel got
slower) or more than MARGIN below it (the figure is stale: re-measure and update the table).
Rows of one program, options and frame count run in one valgrind process, one dump per call of
the counted function (--dump-after), the set-up uninstrumented (--instr-atstart=no and the
programs' CALLGRIND_START_INSTRUMENTATION, tests/bench/callgrind_region.h), so the whole check
costs seconds.

  callgrind_counts.py BUILD_DIR [--docs docs/benchmarks.md] [--margin 0.10] [--print]

The counts are those of x86-64 with AVX2 + FMA (the kernels' dispatched clones, the machine of
record): on a CPU without them the test is skipped (exit 77), as it is meaningless there.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

SECTION = "## Instruction counts the suite enforces"


def parse_table(path):
    """Rows {program, options, variant, frames, function, count} of the enforced table."""
    text = open(path, encoding="utf-8").read()
    start = text.find(SECTION)
    if start < 0:
        sys.exit(f"FAIL: no '{SECTION}' section in {path}")
    rows = []
    for line in text[start:].splitlines()[1:]:
        if line.startswith("## "):
            break
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 6 or not line.startswith("|") or cells[0] in ("program",) or set(cells[0]) <= set("-: "):
            continue
        program, options, variant, frames, function, count = cells
        rows.append(dict(program=program.strip("`"), options=options.strip("`").split(),
                         variant=variant.strip("`"), frames=int(frames), function=function.strip("`"),
                         count=int(count.replace(" ", "").replace(",", ""))))
    if not rows:
        sys.exit(f"FAIL: the table of '{SECTION}' in {path} has no rows")
    return rows


def cpu_flags():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("flags"):
                return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def count_group(build, program, options, variants, frames, function, valgrind):
    """Instructions per frame of each variant, in order, from one valgrind run."""
    exe = os.path.join(build, "tests", "bench", program)
    if not os.access(exe, os.X_OK):
        sys.exit(f"FAIL: {exe} is not built (it is a benchmark the enforced table names)")
    out = tempfile.mkdtemp(prefix="callgrind-counts-")
    try:
        variant_option = options[0]
        cmd = [valgrind, "--tool=callgrind", f"--callgrind-out-file={out}/cg.out", "--instr-atstart=no",
               "--collect-atstart=no", f"--toggle-collect={function}", f"--dump-after={function}", exe,
               variant_option, ",".join(variants), *options[1:], "--frames", str(frames)]
        # meson test sets MALLOC_PERTURB_ (a random byte glibc writes into every allocation and
        # free: thousands of instructions a frame, different in every run) and GST_DEBUG: the
        # counts are of the programs as docs/benchmarks.md runs them, without either
        env = {k: v for k, v in os.environ.items() if k not in ("MALLOC_PERTURB_", "GST_DEBUG")}
        run = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        if run.returncode != 0:
            sys.exit(f"FAIL: {' '.join(cmd)} exited with {run.returncode}:\n{run.stdout[-3000:]}")
        dumps = sorted((f for f in os.listdir(out) if re.fullmatch(r"cg\.out\.\d+", f)),
                       key=lambda f: int(f.rsplit(".", 1)[1]))
        totals = []
        for f in dumps:
            m = re.search(r"^totals: (\d+)", open(os.path.join(out, f)).read(), re.M)
            totals.append(int(m.group(1)) if m else 0)
        if len(totals) != len(variants):
            sys.exit(f"FAIL: {len(totals)} callgrind dumps of {function} for {len(variants)} variants "
                     f"({' '.join(cmd)})")
        return [t / frames for t in totals]
    finally:
        shutil.rmtree(out, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("build")
    ap.add_argument("--docs", default=os.path.join(os.path.dirname(__file__), "..", "..", "docs", "benchmarks.md"))
    ap.add_argument("--margin", type=float, default=0.10)
    ap.add_argument("--print", action="store_true", help="print the counts only (to update the table)")
    args = ap.parse_args()

    missing = {"avx2", "fma"} - cpu_flags()
    if missing:
        print(f"SKIP: this CPU lacks {' '.join(sorted(missing))}; the table counts the AVX2 + FMA clones")
        return 77
    valgrind = shutil.which("valgrind")
    if not valgrind:
        print("FAIL: valgrind is not installed (./setup.sh deps installs the test packages)")
        return 1

    rows = parse_table(args.docs)
    groups = {}
    for r in rows:
        groups.setdefault((r["program"], tuple(r["options"]), r["frames"], r["function"]), []).append(r)
    bad = 0
    for (program, options, frames, function), members in groups.items():
        counts = count_group(args.build, program, list(options), [m["variant"] for m in members], frames,
                             function, valgrind)
        for m, c in zip(members, counts):
            ratio = c / m["count"]
            if args.print:
                verdict = ""
            elif ratio > 1 + args.margin:
                verdict = f"  FAIL: {100 * (ratio - 1):.1f} % more instructions than the documented figure"
                bad += 1
            elif ratio < 1 - args.margin:
                verdict = (f"  FAIL: {100 * (1 - ratio):.1f} % fewer than documented: the figure is stale, "
                           "re-measure and update the table")
                bad += 1
            else:
                verdict = "  ok"
            print(f"{program} {' '.join(options)} {m['variant']:<34} {c:>12,.0f} / frame "
                  f"(docs {m['count']:>12,}, {ratio:5.3f}x){verdict}")
    if bad:
        print(f"{bad} of {len(rows)} counts outside +-{100 * args.margin:.0f} % of docs/benchmarks.md")
        return 1
    print(f"{len(rows)} counts within +-{100 * args.margin:.0f} % of docs/benchmarks.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
