#!/usr/bin/env python3
"""A clean run's TUM trajectory treated as a perturbed run's would be, the reference a battery
case is compared with (docs/slam_robustness.md): --keep-every N keeps poses 0, N, 2N, ... (as
perturb.laser_odom's keep_every_scan keeps scans), --jitter J moves every stamp by a seeded
uniform amount in [-J, +J] seconds (as its scan_stamp_jitter) and sorts by the new stamps.
Scoring the output as the battery scores the perturbed run (strata eval traj ... --interpolate-gap
3, or --stamp-tolerance 0.06) gives what the evaluation itself costs: the chord's error on turns
between kept poses, or, on Intel, whose scans come in bursts 1 ms apart, the scans of a burst
that the metric can no longer tell apart once their stamps jitter.

    tools/thin_tum.py IN.tum OUT.tum --keep-every 8
    tools/thin_tum.py IN.tum OUT.tum --jitter 0.05 --seed 1

Python 3, stdlib only.
"""
import argparse
import random
import sys


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("input")
    p.add_argument("output")
    p.add_argument("--keep-every", type=int, default=1, help="keep every Nth pose (default 1)")
    p.add_argument("--jitter", type=float, default=0.0, help="seconds (default 0)")
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args(argv)
    if a.keep_every < 1 or a.jitter < 0:
        print("thin_tum: error: --keep-every must be >= 1 and --jitter >= 0", file=sys.stderr)
        return 2
    rng = random.Random(a.seed)
    rows = []
    index = 0
    with open(a.input) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            keep = index % a.keep_every == 0
            index += 1
            if not keep:
                continue
            fields = line.split()
            t = float(fields[0]) + (rng.uniform(-a.jitter, a.jitter) if a.jitter > 0 else 0.0)
            rows.append((t, fields[1:]))
    rows.sort(key=lambda r: r[0])
    with open(a.output, "w") as f:
        for t, rest in rows:
            f.write("%.9f %s\n" % (t, " ".join(rest)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
