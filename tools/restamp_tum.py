#!/usr/bin/env python3
"""Moves every stamp of a TUM trajectory by a seeded uniform random amount in [-j, +j] seconds
and writes it sorted by the new stamps: a clean run's trajectory stamped as perturb.laser_odom's
scan_stamp_jitter stamps the scans, the reference a jittered run is compared with (on Intel,
whose scans come in bursts 1 ms apart, the relations metric cannot tell a burst's scans apart
once their stamps jitter, whatever the SLAM did: docs/slam_robustness.md).

    tools/restamp_tum.py IN.tum OUT.tum --jitter 0.05 --seed 1

Python 3, stdlib only.
"""
import argparse
import random
import sys


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("input")
    p.add_argument("output")
    p.add_argument("--jitter", type=float, default=0.05, help="seconds (default 0.05)")
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args(argv)
    rng = random.Random(a.seed)
    rows = []
    with open(a.input) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            fields = line.split()
            t = float(fields[0]) + rng.uniform(-a.jitter, a.jitter)
            rows.append((t, fields[1:]))
    rows.sort(key=lambda r: r[0])
    with open(a.output, "w") as f:
        for t, rest in rows:
            f.write("%.9f %s\n" % (t, " ".join(rest)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
