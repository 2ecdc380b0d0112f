#!/usr/bin/env python3
"""Markdown table of a SLAM battery sweep (sweeps/slam_battery*.yaml, issue #24): one row per
perturbation, one column per log and front end, each cell the final trajectory's error (the
relations metric's mean translation, or the ATE RMSE for a simulated room) and the front end's
unmatched share; a case passes when its error is within 1.5x of the same column's clean run or
within 0.05 m (relations; 0.02 m ATE for the rooms), whichever is larger.

    tools/battery_table.py out/slam_battery
    tools/battery_table.py out/slam_battery --metric eval_frontend.trans_mean

Exit status 1 when a case fails (or a run failed). Python 3, stdlib only.
"""
import argparse
import json
import os
import sqlite3
import sys


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("dir", help="a sweep folder (holding sweep.db)")
    p.add_argument("--metric", help="the error to tabulate (default: eval_slam.trans_mean, or "
                   "eval_slam.ate_rmse where a run has no relations figure)")
    a = p.parse_args(argv)
    db_file = os.path.join(a.dir, "sweep.db")
    if not os.path.isfile(db_file):
        print(f"battery_table: error: no {db_file}", file=sys.stderr)
        return 2
    db = sqlite3.connect(f"file:{db_file}?mode=ro", uri=True)
    (axes_json,) = db.execute("SELECT axes FROM sweep").fetchone() or ("[]",)
    axes = json.loads(axes_json)
    order = {x["name"]: x["variants"] for x in axes}
    cells, columns = {}, []
    for variants, dataset, exit_code, metrics in db.execute(
            "SELECT variants, dataset, exit_code, metrics FROM runs"):
        v = json.loads(variants)
        m = json.loads(metrics or "{}")
        col = (dataset, v.get("frontend", ""))
        if col not in columns:
            columns.append(col)
        key = a.metric or ("eval_slam.trans_mean" if "eval_slam.trans_mean" in m
                           else "eval_slam.ate_rmse")
        cells[(v.get("perturbation", ""), col)] = (
            None if exit_code != 0 else m.get(key), m.get("slam.unmatched_share"),
            key.endswith("ate_rmse"))
    columns.sort()
    header = "| perturbation | " + " | ".join(f"{d} {f}" for d, f in columns) + " |"
    print(header)
    print("|" + "---|" * (len(columns) + 1))
    failed = 0
    for row in order.get("perturbation", []):
        out = [row]
        for col in columns:
            err, share, ate = cells.get((row, col), (None, None, False))
            clean = cells.get(("clean", col), (None, None, False))[0]
            if err is None:
                out.append("failed")
                failed += 1
                continue
            bound = max(1.5 * clean, 0.02 if ate else 0.05) if clean is not None else None
            ok = bound is None or err <= bound
            failed += 0 if ok else 1
            text = f"{err:.4f}" + ("" if ok else " **over**")
            if share is not None and share > 0.0005:
                text += f" ({100 * share:.1f} % unmatched)"
            out.append(text)
        print("| " + " | ".join(out) + " |")
    unit = "m"
    print(f"\n{failed} case(s) over their bound (1.5x clean, or 0.05 m relations / 0.02 m ATE)"
          f"; errors in {unit}.")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
