#!/usr/bin/env python3
"""Markdown table of a SLAM battery sweep (sweeps/slam_battery*.yaml, issue #24): one row per
perturbation, one column per log and front end. Each cell: the final trajectory's error (the
relations metric's mean translation, or the ATE RMSE for a simulated room), the share of the
distance the front end drove on poses no match confirmed where above 0.05 %, and whether the
case passes: within 1.5x of its reference or within 0.05 m (0.02 m ATE), whichever is larger.

The reference is the clean run of the same column, scored as the case is scored: for a case
that keeps one scan in N (perturb.keep_every_scan) the clean trajectory thinned alike and
interpolated (tools/thin_tum.py, eval's interpolate_gap); for jittered scan stamps
(scan_stamp_jitter) the clean trajectory's stamps jittered alike and matched with the same
tolerance; otherwise the clean run's own figure. So a case is charged with what the SLAM did, not
with what the evaluation of a thinned or re-stamped trajectory costs (docs/slam_robustness.md).

    tools/battery_table.py out/slam_battery [--strata build/bin/strata]

Exit status 1 when a case fails or a run failed. Python 3, stdlib only.
"""
import argparse
import json
import os
import re
import sqlite3
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def setting(overrides, key):
    """The value of `key` (e.g. perturb.keep_every_scan) in a run's --set overrides, or None."""
    for o in overrides:
        if o.startswith(key + "="):
            return o.split("=", 1)[1]
    return None


def reference(strata, run_dir, overrides, ground_truth):
    """The clean run's trajectory scored as a run with these overrides is scored."""
    clean = os.path.join(run_dir, "slam.tum")
    keep = setting(overrides, "perturb.keep_every_scan")
    jitter = setting(overrides, "perturb.scan_stamp_jitter")
    gap = setting(overrides, "eval_slam.interpolate_gap")
    tolerance = setting(overrides, "eval_slam.stamp_tolerance")
    if keep is None and jitter is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        thinned = os.path.join(tmp, "reference.tum")
        cmd = [sys.executable, os.path.join(HERE, "thin_tum.py"), clean, thinned]
        if keep is not None:
            cmd += ["--keep-every", keep]
        if jitter is not None:
            cmd += ["--jitter", jitter]
        subprocess.run(cmd, check=True)
        ev = [strata, "eval", "traj", thinned, ground_truth, "--json"]
        if gap is not None:
            ev += ["--interpolate-gap", gap]
        if tolerance is not None:
            ev += ["--stamp-tolerance", tolerance]
        out = subprocess.run(ev, check=True, capture_output=True, text=True).stdout
        return json.loads(out)["trans_mean_m"]


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("dir", help="a sweep folder (holding sweep.db)")
    p.add_argument("--strata", default="build/bin/strata", help="the strata binary (eval traj)")
    a = p.parse_args(argv)
    db_file = os.path.join(a.dir, "sweep.db")
    if not os.path.isfile(db_file):
        print(f"battery_table: error: no {db_file}", file=sys.stderr)
        return 2
    db = sqlite3.connect(f"file:{db_file}?mode=ro", uri=True)
    (axes_json,) = db.execute("SELECT axes FROM sweep").fetchone() or ("[]",)
    order = {x["name"]: [v["name"] if isinstance(v, dict) else v for v in x["variants"]]
             for x in json.loads(axes_json)}
    runs, columns = {}, []
    for variants, dataset, exit_code, metrics, overrides, run_dir in db.execute(
            "SELECT variants, dataset, exit_code, metrics, overrides, run_dir FROM runs"):
        v = json.loads(variants)
        col = (dataset, v.get("frontend", ""))
        if col not in columns:
            columns.append(col)
        m = json.loads(metrics or "{}")
        ate = "eval_slam.trans_mean" not in m and "eval_slam.ate_rmse" in m
        err = m.get("eval_slam.ate_rmse" if ate else "eval_slam.trans_mean")
        runs[(v.get("perturbation", ""), col)] = {
            "ok": exit_code == 0, "err": err, "ate": ate, "share": m.get("slam.unmatched_share"),
            "overrides": json.loads(overrides or "[]"), "dir": os.path.join(a.dir, run_dir)}
    columns.sort()
    print("| perturbation | " + " | ".join(f"{d} `{f}`" for d, f in columns) + " |")
    print("|" + "---|" * (len(columns) + 1))
    failed = 0
    for row in order.get("perturbation", []):
        out = [row]
        for col in columns:
            r = runs.get((row, col))
            clean = runs.get(("clean", col))
            if r is None:
                out.append("not run")
                continue
            if not r["ok"] or r["err"] is None:
                out.append("**failed**")
                failed += 1
                continue
            ref = clean["err"] if clean and clean["ok"] else None
            gt = setting(r["overrides"], "eval_slam.ground_truth")
            if clean and clean["ok"] and not r["ate"] and gt:
                thinned = reference(a.strata, clean["dir"], r["overrides"], gt)
                ref = thinned if thinned is not None else ref
            floor = 0.02 if r["ate"] else 0.05
            bound = max(1.5 * ref, floor) if ref is not None else None
            ok = bound is None or r["err"] <= bound
            failed += 0 if ok else 1
            text = f"{r['err']:.4f}"
            if ref is not None and ref != (clean or {}).get("err"):
                text += f" (ref. {ref:.4f})"
            if r["share"] is not None and r["share"] > 0.0005:
                text += f", {100 * r['share']:.1f} % unmatched"
            out.append(text + ("" if ok else " **over**"))
        print("| " + " | ".join(out) + " |")
    print(f"\nErrors in metres; {failed} case(s) over their bound or failed.")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
