#!/usr/bin/env python3
"""Markdown table of a sweep's results: per point (and dataset), the mean and standard
deviation over its seeds of each metric named, from DIR/sweep.db (strata sweep).

    tools/sweep_table.py out/ablation eval_fused.detection_rate eval_fused.false_obstacle_rate
    tools/sweep_table.py out/ablation --percent eval_fused.detection_rate ...

Failed runs are counted in the n column and left out of the means. Python 3, stdlib only.
"""
import argparse
import json
import math
import os
import sqlite3
import sys


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("dir", help="a sweep folder (holding sweep.db)")
    p.add_argument("metrics", nargs="+", help="metric names, e.g. eval_fused.detection_rate")
    p.add_argument("--percent", action="store_true", help="print the metrics as percentages")
    p.add_argument("--sort", help="sort the rows by this metric's mean, descending")
    a = p.parse_args(argv)
    db_file = os.path.join(a.dir, "sweep.db")
    if not os.path.isfile(db_file):
        print(f"sweep_table: error: no {db_file}", file=sys.stderr)
        return 2
    db = sqlite3.connect(f"file:{db_file}?mode=ro", uri=True)
    (axes_json,) = db.execute("SELECT axes FROM sweep").fetchone() or ("[]",)
    axes = [x["name"] for x in json.loads(axes_json)]
    order = {x["name"]: x["variants"] for x in json.loads(axes_json)}
    groups = {}
    for point, variants, dataset, exit_code, metrics in db.execute(
            "SELECT point, variants, dataset, exit_code, metrics FROM runs"):
        v = json.loads(variants)
        key = (tuple(v.get(x, "") for x in axes), dataset)
        g = groups.setdefault(key, {"n": 0, "failed": 0, "values": {m: [] for m in a.metrics}})
        g["n"] += 1
        if exit_code != 0:
            g["failed"] += 1
            continue
        m = json.loads(metrics)
        for name in a.metrics:
            if name in m:
                g["values"][name].append(m[name])
    unknown = [m for m in a.metrics if not any(g["values"][m] for g in groups.values())]
    if unknown:
        print(f"sweep_table: error: no run has {', '.join(unknown)}", file=sys.stderr)
        return 2
    scale = 100.0 if a.percent else 1.0

    def stats(xs):
        if not xs:
            return None, None
        mean = sum(xs) / len(xs)
        sd = math.sqrt(sum((x - mean) ** 2 for x in xs) / (len(xs) - 1)) if len(xs) > 1 else 0.0
        return mean * scale, sd * scale

    keys = sorted(groups, key=lambda k: ([order[x].index(v) for x, v in zip(axes, k[0])], k[1]))
    if a.sort:
        keys.sort(key=lambda k: -(stats(groups[k]["values"].get(a.sort, []))[0] or -1e300))
    unit = " (%)" if a.percent else ""
    print("| " + " | ".join(axes + ["dataset", "n"] + [m + unit for m in a.metrics]) + " |")
    print("|" + "---|" * (len(axes) + 2 + len(a.metrics)))
    for k in keys:
        g = groups[k]
        cells = list(k[0]) + [k[1], str(g["n"]) + (f" ({g['failed']} failed)" if g["failed"] else "")]
        for m in a.metrics:
            mean, sd = stats(g["values"][m])
            cells.append("n/a" if mean is None else f"{mean:.2f} ± {sd:.2f}" if a.percent
                         else f"{mean:.4g} ± {sd:.2g}")
        print("| " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
