#!/usr/bin/env python3
"""Accuracy of `strata calibrate` over simulated board captures: for each number of poses and
each seed, render scenes/calib_board.yaml with that seed and pose count (strata sim), calibrate
it from an initial guess, and compare the estimate with the capture's true calibration.yaml.

    tools/calib_accuracy.py --poses 10,20 --seeds 1-20 --out out/calib_accuracy
    tools/calib_accuracy.py --poses 20 --seeds 1-5 --set calibration.board.base=1.0
    tools/calib_accuracy.py --poses 20 --calibrate-set calibrate.use_right_image=false

Prints, per pose count, a markdown row: the position error |c_est - c_true| (m) and the rotation
error (the angle of R_est R_true^T, deg), median and largest over the seeds, how many seeds meet
the bounds given with --bound, and, per component (x, y, z, roll, pitch, yaw), the RMS error over
the seeds divided by the mean reported standard deviation (1: the reported sigmas are right).
--json FILE writes every run's numbers. Python 3, stdlib only.
"""
import argparse
import concurrent.futures
import json
import math
import os
import re
import subprocess
import sys


def parse_range(text):
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out.extend(range(int(a), int(b) + 1))
        else:
            out.append(int(part))
    return out


def read_extrinsics(path):
    """laser_to_camera of a calibration.yaml: (R row-major 3x3, t)."""
    text = open(path).read()
    block = text[text.index("laser_to_camera:"):]
    rot = re.search(r"rotation:\s*\[([^\]]*)\]", block, re.S).group(1)
    tra = re.search(r"translation:\s*\[([^\]]*)\]", block, re.S).group(1)
    r = [float(x) for x in rot.replace("\n", " ").split(",")]
    t = [float(x) for x in tra.split(",")]
    return [r[0:3], r[3:6], r[6:9]], t


def matmul_bt(a, b):
    """a * b^T for 3x3 lists."""
    return [[sum(a[i][k] * b[j][k] for k in range(3)) for j in range(3)] for i in range(3)]


def log_so3(r):
    """Rotation vector (rad) of a rotation matrix."""
    c = max(-1.0, min(1.0, (r[0][0] + r[1][1] + r[2][2] - 1.0) / 2.0))
    angle = math.acos(c)
    v = [r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]]
    s = math.sin(angle)
    k = 0.5 if s < 1e-9 else angle / (2.0 * s)
    return [k * x for x in v]


def run_one(args, poses, seed):
    cap = os.path.join(args.out, f"capture_p{poses}_s{seed}")
    cal = os.path.join(args.out, f"calib_p{poses}_s{seed}")
    sim = [args.strata, "sim", args.scene, cap, "--set", f"seed={seed}",
           "--set", f"calibration.poses.count={poses}"]
    for s in args.set or []:
        sim += ["--set", s]
    r = subprocess.run(sim, capture_output=True, text=True)
    if r.returncode != 0:
        return {"poses": poses, "seed": seed, "error": "sim: " + r.stderr.strip()[-400:]}
    calib = [args.strata, "calibrate", cap, "--init", args.init,
             "--out", os.path.join(cal, "calibration.yaml")]
    for s in args.calibrate_set or []:
        calib += ["--set", s]
    r = subprocess.run(calib, capture_output=True, text=True)
    report_file = os.path.join(cal, "calibration_report.json")
    if r.returncode != 0 or not os.path.isfile(report_file):
        return {"poses": poses, "seed": seed, "exit": r.returncode,
                "error": "calibrate: " + r.stderr.strip()[-400:]}
    report = json.load(open(report_file))
    r_true, t_true = read_extrinsics(os.path.join(cap, "calibration.yaml"))
    r_est, t_est = read_extrinsics(os.path.join(cal, "calibration.yaml"))
    dpos = [e - t for e, t in zip(t_est, t_true)]
    # R_est = Exp(delta) R_true: delta about the laser's axes, as the reported sigmas are.
    delta = [math.degrees(x) for x in log_so3(matmul_bt(r_est, r_true))]
    return {
        "poses": poses, "seed": seed, "used": report["used_poses"],
        "position_error_m": math.sqrt(sum(x * x for x in dpos)),
        "rotation_error_deg": math.sqrt(sum(x * x for x in delta)),
        "error": None, "dpos_m": dpos, "drot_deg": delta,
        "position_sigma_m": report["position_sigma_m"],
        "rotation_sigma_deg": report["rotation_sigma_deg"],
        "residual_rms_px": report["residual_rms_px"],
    }


def median(xs):
    s = sorted(xs)
    n = len(s)
    return s[n // 2] if n % 2 else 0.5 * (s[n // 2 - 1] + s[n // 2])


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--strata", default="build/bin/strata")
    p.add_argument("--scene", default="scenes/calib_board.yaml")
    p.add_argument("--poses", default="10,20", help="pose counts, e.g. 5,10,20")
    p.add_argument("--seeds", default="1-20", help="seeds, e.g. 1-20 or 1,2,5")
    p.add_argument("--init", default="0.1,0.1,0.33,10,-10,10",
                   help="initial guess x,y,z,roll,pitch,yaw (m, deg)")
    p.add_argument("--bound", action="append", default=[],
                   help="POSES:METRES:DEG, e.g. 10:0.01:0.3 (repeatable)")
    p.add_argument("--set", action="append", help="a strata sim override (repeatable)")
    p.add_argument("--calibrate-set", action="append",
                   help="a strata calibrate --set, e.g. calibrate.use_right_image=false")
    p.add_argument("--out", default="out/calib_accuracy")
    p.add_argument("-j", type=int, default=os.cpu_count() or 1)
    p.add_argument("--json", help="write every run's numbers to this file")
    a = p.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    bounds = {}
    for b in a.bound:
        n, m, d = b.split(":")
        bounds[int(n)] = (float(m), float(d))
    jobs = [(n, s) for n in parse_range(a.poses) for s in parse_range(a.seeds)]
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.j) as ex:
        runs = list(ex.map(lambda job: run_one(a, *job), jobs))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(runs, f, indent=1)
    print("| poses | seeds | position error, median / largest | rotation error, median / largest "
          "| within bounds | RMS error / reported sigma (x y z roll pitch yaw) |")
    print("|---|---|---|---|---|---|")
    status = 0
    for n in parse_range(a.poses):
        ok = [r for r in runs if r["poses"] == n and not r["error"]]
        bad = [r for r in runs if r["poses"] == n and r["error"]]
        for r in bad:
            print(f"poses {n} seed {r['seed']}: {r['error']}", file=sys.stderr)
        if not ok:
            print(f"| {n} | 0 of {len(bad)} | - | - | - | - |")
            status = 1
            continue
        pe = [r["position_error_m"] for r in ok]
        re_ = [r["rotation_error_deg"] for r in ok]
        within = "-"
        if n in bounds:
            m, d = bounds[n]
            k = sum(1 for r in ok if r["position_error_m"] <= m and r["rotation_error_deg"] <= d)
            within = f"{k} of {len(ok) + len(bad)} ({m * 1e3:g} mm, {d:g} deg)"
        ratios = []
        for i in range(6):
            err = [(r["dpos_m"] + r["drot_deg"])[i] for r in ok]
            sig = [(r["position_sigma_m"] + r["rotation_sigma_deg"])[i] for r in ok]
            rms = math.sqrt(sum(e * e for e in err) / len(err))
            ratios.append(rms / (sum(sig) / len(sig)))
        print(f"| {n} | {len(ok)} of {len(ok) + len(bad)} | {median(pe) * 1e3:.1f} / "
              f"{max(pe) * 1e3:.1f} mm | {median(re_):.3f} / {max(re_):.3f} deg | {within} | "
              + " ".join(f"{x:.2f}" for x in ratios) + " |")
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
