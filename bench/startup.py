#!/usr/bin/env python3
"""Whole-process wall time of slidelink binaries, run alternately (the VM's
speed drifts), as medians (docs/performance-notes.md, issue 13).

  bench/startup.py [--runs N] BINARY... -- ARGS...

Runs each BINARY with ARGS N times (default 60), one after the other in turn.
For `run` it reads the simulate time from the summary line and reports wall
- simulate as well. Example, the start binary against the new one:

  bench/startup.py /tmp/old/slidelink build/slidelink -- run cases/fig07_deploy_rotate.json \
      --set formulation=consistent --set beam.elements=4 --csv /tmp/o.csv
"""
import re
import statistics
import subprocess
import sys
import time


def once(cmd):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    wall = (time.perf_counter() - t0) * 1e3
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr.decode()}")
    m = re.search(rb"([0-9.]+) ms\)\n", p.stderr)
    return wall, float(m.group(1)) if m else None


def main():
    argv = sys.argv[1:]
    runs = 60
    if argv[:1] == ["--runs"]:
        runs, argv = int(argv[1]), argv[2:]
    sep = argv.index("--")
    bins, args = argv[:sep], argv[sep + 1:]
    res = {b: [] for b in bins}
    for b in bins:
        once([b] + args)  # warm the page cache
    for _ in range(runs):
        for b in bins:
            res[b].append(once([b] + args))
    first = None
    for b, v in res.items():
        wall = statistics.median(w for w, _ in v)
        first = first or wall
        line = f"{b}: wall {wall:.2f} ms ({wall / first:.3f})"
        if all(s is not None for _, s in v):
            line += (f", simulate {statistics.median(s for _, s in v):.2f} ms,"
                     f" wall - simulate {statistics.median(w - s for w, s in v):.2f} ms")
        print(line)


if __name__ == "__main__":
    main()
