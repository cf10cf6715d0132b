# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
"""Every command in README.md and docs/**/*.md runs (issue 15): a doc example cannot rot.

The convention, for whoever writes docs (docs/architecture.md, "Examples in the docs"):

  every fenced block has an info string;
  ```sh                  commands, run as written;
  ```sh interrupt=N      runs until stopped (a live source): Ctrl-C (SIGINT) after N s, exit 0;
  ```sh display          opens a window: run with autovideosink replaced by fakesink (no display
                         here), listed;
  ```sh skip=REASON      not run (a camera, a board, a benchmark build), listed with the reason;
  ```console             a transcript: its `$ ` lines are run, the output is not compared;
  ```yaml file=NAME      (any other kind with file=) written to NAME for the blocks after it;
  anything else (text, yaml, ...) is not a command. A block without an info string, or a
  command-like line in an indented code block, fails the test.

The blocks of one page run in order in a fresh directory holding a `pipelines` symlink to the
source's (the docs' paths are from the source root), so a block may use what an earlier block of
the same page made. A block identical to one already run on another page (the line-laser
calibration several pages start with) is not run again: the files it made there are copied in,
and it is listed as such. Each block is one `bash -eo pipefail` script with a 300 s bound; tools and
plugins come from the build (meson's test environment). Prints every block run with its time,
every block skipped with why; fails on a block that exits non-zero or times out.
"""
import glob
import os
import shutil
import re
import shlex
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.environ.get("LASER3D_SOURCE_ROOT", os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__)))))
BLOCK_LIMIT_S = 300
COMMAND_WORDS = ("gst-launch-1.0", "gst-inspect-1.0", "./pipelines/", "pipelines/", "laser3d-",
                 "meson ", "ninja ", "./setup.sh", "sudo ", "valgrind ", "cross/", "ssh ", "scp ")
FENCE = re.compile(r"^(\s*)```(.*)$")


def pages():
    found = [os.path.join(ROOT, "README.md")]
    found += sorted(glob.glob(os.path.join(ROOT, "docs", "**", "*.md"), recursive=True))
    return found


def blocks(path):
    """(line, info, text) of every fenced block; problems found on the way."""
    out, problems = [], []
    lines = open(path, encoding="utf-8").read().split("\n")
    i = 0
    previous_blank = True
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            line = lines[i]
            if (previous_blank and line.startswith("    ") and
                    line.strip().startswith(COMMAND_WORDS)):
                problems.append("%s:%d: a command in an indented code block: fence it (```sh)"
                                % (os.path.relpath(path, ROOT), i + 1))
            previous_blank = not line.strip() or (previous_blank and line.startswith("    "))
            i += 1
            continue
        info, start, body = m.group(2).strip(), i + 1, []
        i += 1
        while i < len(lines) and not FENCE.match(lines[i]):
            body.append(lines[i])
            i += 1
        i += 1
        previous_blank = True
        if not info:
            problems.append("%s:%d: a fenced block without an info string (sh, console, text, "
                            "yaml, ...)" % (os.path.relpath(path, ROOT), start))
        out.append((start, info, "\n".join(body)))
    return out, problems


def parse_info(info):
    words = shlex.split(info)
    kind, options = (words[0] if words else ""), {}
    for w in words[1:]:
        key, _, value = w.partition("=")
        options[key] = value
    return kind, options


def run_block(script, cwd, env, interrupt_s):
    started = time.monotonic()
    proc = subprocess.Popen(["bash", "-eo", "pipefail", "-c", script], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=interrupt_s if interrupt_s else BLOCK_LIMIT_S)
        timed_out = False
    except subprocess.TimeoutExpired:
        if interrupt_s:  # Ctrl-C, as a user stops a live pipeline
            os.killpg(proc.pid, signal.SIGINT)
            try:
                out, _ = proc.communicate(timeout=30)
                timed_out = False
            except subprocess.TimeoutExpired:
                timed_out = True
        else:
            timed_out = True
        if timed_out:
            os.killpg(proc.pid, signal.SIGKILL)
            out, _ = proc.communicate()
    return proc.returncode, timed_out, out.decode(errors="replace"), time.monotonic() - started


def files_under(top):
    out = set()
    for d, _, names in os.walk(top):
        for n in names:
            out.add(os.path.relpath(os.path.join(d, n), top))
    return out


def main():
    env = dict(os.environ)
    env.setdefault("GST_DEBUG", "*:1")
    ran, skipped, failures, problems = [], [], [], []
    total_started = time.monotonic()
    only = sys.argv[1:]  # page names to run (development)
    made = {}  # block text -> (where it ran, {relative path: cached copy})
    cache = tempfile.mkdtemp(prefix="laser3d-docs-cache-")
    for page in pages():
        rel = os.path.relpath(page, ROOT)
        found, page_problems = blocks(page)
        problems += page_problems
        if only and not any(o in rel for o in only):
            continue
        runnable = [(line, *parse_info(info), text) for line, info, text in found
                    if parse_info(info)[0] in ("sh", "console") or "file" in parse_info(info)[1]]
        if not runnable:
            continue
        with tempfile.TemporaryDirectory(prefix="laser3d-docs-") as work:
            os.symlink(os.path.join(ROOT, "pipelines"), os.path.join(work, "pipelines"))
            for line, kind, options, text in runnable:
                where = "%s:%d" % (rel, line)
                if kind not in ("sh", "console"):  # a file the next blocks use
                    with open(os.path.join(work, options["file"]), "w", encoding="utf-8") as f:
                        f.write(text + "\n")
                    continue
                if "skip" in options:
                    if not options["skip"]:
                        problems.append(where + ": skip= needs a reason")
                    skipped.append((where, options["skip"]))
                    continue
                script = text
                if kind == "console":
                    script = "\n".join(l[2:] for l in text.split("\n") if l.startswith("$ "))
                note = ""
                if "display" in options:
                    script = script.replace("autovideosink", "fakesink")
                    note = " (autovideosink -> fakesink)"
                interrupt = float(options["interrupt"]) if options.get("interrupt") else 0
                if interrupt:
                    note += " (Ctrl-C after %g s)" % interrupt
                if script in made and not interrupt:
                    first, copies = made[script]
                    for rel_path, copy in copies.items():
                        os.makedirs(os.path.dirname(os.path.join(work, rel_path)), exist_ok=True)
                        shutil.copy(copy, os.path.join(work, rel_path))
                    print("%-45s   same block as %s: its %d files copied" % (where, first, len(copies)),
                          flush=True)
                    ran.append((where, 0.0, " (reused)"))
                    continue
                before = files_under(work)
                rc, timed_out, out, seconds = run_block(script, work, env, interrupt)
                copies = {}
                for rel_path in sorted(files_under(work) - before):
                    copy = os.path.join(cache, str(len(made)), rel_path)
                    os.makedirs(os.path.dirname(copy), exist_ok=True)
                    shutil.copy(os.path.join(work, rel_path), copy)
                    copies[rel_path] = copy
                made.setdefault(script, (where, copies))
                ran.append((where, seconds, note))
                status = "ok" if rc == 0 and not timed_out else (
                    "TIMEOUT" if timed_out else "FAILED (exit %d)" % rc)
                print("%-45s %6.1f s  %s%s" % (where, seconds, status, note), flush=True)
                if status != "ok":
                    failures.append(where)
                    print("---- %s\n%s\n---- output:\n%s----" % (where, script, out[-4000:]),
                          flush=True)
    print("\nskipped (%d):" % len(skipped))
    for where, why in skipped:
        print("  %-45s %s" % (where, why))
    for p in problems:
        print("PROBLEM: " + p)
    print("\n%d blocks run in %.0f s, %d skipped, %d failed, %d convention problems"
          % (len(ran), time.monotonic() - total_started, len(skipped), len(failures),
             len(problems)))
    shutil.rmtree(cache, ignore_errors=True)
    return 1 if failures or problems else 0


if __name__ == "__main__":
    sys.exit(main())
