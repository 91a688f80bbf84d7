#!/usr/bin/env python3
"""Where a build tree's compile time goes.

Usage: scripts/compile-profile.py BUILD_DIR [--top N] [--headers] [--jobs N]

From BUILD_DIR/.ninja_log (ninja records each step's start and end): total step-seconds, the
top translation units, per-target compile and link totals. The log keeps the newest entry of
each output, so profile a clean build (`rm -rf BUILD_DIR` first, `CCACHE_DISABLE=1` so that
the compiler really runs).

With --headers, from BUILD_DIR/compile_commands.json: for every unit, the first header outside
the repository on each include chain (`g++ -H`, preprocessing only), how many units reach each
one, and what parsing it alone costs (`-fsyntax-only` of a file that includes just it, with a
unit's own flags); units x cost estimates the time that header takes in the whole build.
A precompiled header is reported as it is reached: its generated cmake_pch.hxx (with -E the
compiler reads the header text, so the units x cost column shows what the .gch saves).
"""

import argparse
import collections
import json
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor


def read_ninja_log(build_dir):
    path = os.path.join(build_dir, ".ninja_log")
    if not os.path.exists(path):
        sys.exit(f"compile-profile: {path} does not exist (build the tree with ninja first)")
    newest = {}
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                continue
            fields = line.rstrip("\n").split("\t")
            if len(fields) < 5:
                continue
            start, end, output, command = int(fields[0]), int(fields[1]), fields[3], fields[4]
            newest[output] = (start, end, command)  # a later entry replaces an earlier one
    # A step with several outputs is logged once per output: count it once, by its first one.
    steps, seen = {}, set()
    for output, (start, end, command) in newest.items():
        if (start, end, command) not in seen:
            seen.add((start, end, command))
            steps[output] = (end - start) / 1000.0
    return steps


def target_of(output):
    m = re.search(r"CMakeFiles/([^/]+)\.dir/", output)
    return m.group(1) if m else None


def print_steps(steps, top):
    units = {o: s for o, s in steps.items() if o.endswith(".o")}
    others = {o: s for o, s in steps.items() if not o.endswith(".o")}
    total = sum(steps.values())
    print(f"steps: {len(steps)}, {total:.0f} step-seconds in all "
          f"({sum(units.values()):.0f} s in {len(units)} compile units, "
          f"{sum(others.values()):.0f} s in {len(others)} other steps: links, archives, PCH, ...)")
    print(f"\ntop {top} compile units (s):")
    for o, s in sorted(units.items(), key=lambda kv: -kv[1])[:top]:
        print(f"  {s:7.1f}  {o}")
    print(f"\ntop {top} other steps (s):")
    for o, s in sorted(others.items(), key=lambda kv: -kv[1])[:top]:
        print(f"  {s:7.1f}  {o}")
    per_target = collections.defaultdict(lambda: [0.0, 0])
    for o, s in units.items():
        t = target_of(o) or "?"
        per_target[t][0] += s
        per_target[t][1] += 1
    print("\nper target: compile s (units, s/unit)")
    for t, (s, n) in sorted(per_target.items(), key=lambda kv: -kv[1][0]):
        print(f"  {s:7.1f}  ({n:3d}, {s / n:4.1f})  {t}")


def compile_argv(entry):
    argv = entry.get("arguments") or shlex.split(entry["command"])
    if argv and os.path.basename(argv[0]) == "ccache":
        argv = argv[1:]
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a in ("-o", "-MF", "-MT", "-MQ"):
            i += 2
            continue
        if a in ("-c", "-MD", "-MMD") or a == entry["file"]:
            i += 1
            continue
        out.append(a)
        i += 1
    return out


def source_dir(build_dir):
    """The source tree the build was configured from (its CMakeCache), else this checkout."""
    try:
        with open(os.path.join(build_dir, "CMakeCache.txt")) as f:
            for line in f:
                if line.startswith("CMAKE_HOME_DIRECTORY:INTERNAL="):
                    return os.path.realpath(line.split("=", 1)[1].strip())
    except OSError:
        pass
    return os.path.realpath(os.path.join(os.path.dirname(__file__), ".."))


def entry_headers(entry, repo, build):
    """The first header outside the repository on each include chain of one unit."""
    argv = compile_argv(entry) + ["-E", "-H", "-o", os.devnull, entry["file"]]
    r = subprocess.run(argv, cwd=entry["directory"], capture_output=True, text=True)
    found, stack = set(), []  # stack[d] = is the header at depth d+1 inside the repository
    for line in r.stderr.splitlines():
        m = re.match(r"^(\.+) (.*)$", line)
        if not m:
            continue
        depth, header = len(m.group(1)), os.path.realpath(m.group(2))
        del stack[depth - 1:]
        parent_inside = all(stack) if stack else True
        inside = header.startswith(repo + os.sep) and not header.startswith(build + os.sep)
        if header.endswith(".gch"):
            inside = False
        if parent_inside and not inside:
            found.add(m.group(2) if header.endswith(".gch") else header)
        stack.append(inside and parent_inside)
    return found


def header_cost(header, entry):
    with tempfile.NamedTemporaryFile("w", suffix=".cpp", delete=False) as f:
        f.write(f'#include "{header}"\n')
        name = f.name
    try:
        argv = compile_argv(entry) + ["-fsyntax-only", name]
        t = time.perf_counter()
        r = subprocess.run(argv, cwd=entry["directory"], capture_output=True, text=True)
        dt = time.perf_counter() - t
        return dt if r.returncode == 0 else None
    finally:
        os.unlink(name)


def print_headers(build_dir, top, jobs):
    repo, build = source_dir(build_dir), os.path.realpath(build_dir)
    with open(os.path.join(build_dir, "compile_commands.json")) as f:
        # Unity builds compile build-tree files (Unity/unity_N_cxx.cxx) that include the sources.
        entries = [e for e in json.load(f) if e["file"].endswith((".cpp", ".cc", ".cxx"))]
    with ThreadPoolExecutor(jobs) as pool:
        per_unit = list(pool.map(lambda e: (e, entry_headers(e, repo, build)), entries))
    reach = collections.defaultdict(list)
    for e, headers in per_unit:
        for h in headers:
            reach[h].append(e)
    ranked = sorted(reach.items(), key=lambda kv: -len(kv[1]))[: top * 3]
    print(f"\nthird-party headers entered from the project's code, over {len(entries)} units")
    print("  units   parse s   units x s  header")
    rows = []
    with ThreadPoolExecutor(jobs) as pool:
        costs = list(pool.map(lambda kv: (kv, header_cost(kv[0], kv[1][0])
                                          if not kv[0].endswith(".gch") else None), ranked))
    for (h, es), cost in costs:
        rows.append((len(es) * (cost or 0.0), len(es), cost, h))
    for est, n, cost, h in sorted(rows, key=lambda r: -r[0])[:top]:
        c = f"{cost:7.2f}" if cost is not None else "      -"
        print(f"  {n:5d}  {c}  {est:9.0f}  {h}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("build_dir")
    ap.add_argument("--top", type=int, default=20)
    ap.add_argument("--headers", action="store_true",
                    help="also rank third-party headers by units x parse cost (runs g++ -E -H)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    print_steps(read_ninja_log(args.build_dir), args.top)
    if args.headers:
        print_headers(args.build_dir, args.top, args.jobs)


if __name__ == "__main__":
    main()
