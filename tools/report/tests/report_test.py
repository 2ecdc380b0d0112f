#!/usr/bin/env python3
"""strata-report (`strata report DIR`) on a fake sweep folder and a fake run folder.

Standard library only. The fixtures follow the contract of report_data.h: a sweep folder
(sweep.db with the tables sweep, runs and values_, 2 axes of 2 and 3 variants, 2 seeds, one
failed point, each run's folder with a map render, a map_server map and a TUM trajectory) and a
run folder (metrics.json, a render with its map, a map that has only its PGM, a trajectory).

  report_test.py --tool bin/strata-report --out DIR [CliTest | BrowserTest]

CliTest runs the tool: exit codes, error lines, the page's model, nothing external.
BrowserTest loads both pages in headless Chromium (Debian package chromium) with #selftest and
reads the page's own verdict (report.js: no console error, every chart canvas drawn, the table
sorted ascending then descending by a numeric column, every picture and trajectory drawn), and
keeps a screenshot of each page under DIR (and in $STRATA_ARTIFACTS_DIR when set). Without
Chromium it exits 77 (ctest: skipped), or fails when $CI is set.
"""

import argparse
import html
import json
import os
import re
import shutil
import sqlite3
import struct
import subprocess
import sys
import tempfile
import unittest
import zlib

TOOL = None  # set from --tool
OUT = None   # set from --out

AXES = [{"name": "matcher", "variants": ["bm", "sgbm"]},
        {"name": "map", "variants": ["laser", "fused", "stereo"]}]
DATASET = "paper_room"
SEEDS = [1, 2]
FAILED_POINT = {"matcher": "sgbm", "map": "stereo"}
# Markup in an error must reach the page as text: it cannot end the data's <script> element.
FAILED_ERROR = "slam: scan matcher diverged at t=12.3 s (<unstable> & lost) </script><b>x</b>"
METRICS = ["eval.detection_rate", "eval.iou"]

# A 40 x 30 map of 0.1 m cells, origin (-1, -0.5): x in [-1, 3], y in [-0.5, 2.5].
WIDTH, HEIGHT, RES, ORIGIN = 40, 30, 0.1, (-1.0, -0.5)


# --- Fixtures --------------------------------------------------------------------------------

def png_rgb(width, height, pixel):
    """An 8-bit RGB PNG; pixel(col, row) gives (r, g, b), row 0 the top."""
    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data +
                struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    raw = b"".join(b"\0" + bytes(c for col in range(width) for c in pixel(col, row))
                   for row in range(height))
    return (b"\x89PNG\r\n\x1a\n" +
            chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def cell_class(col, row):
    """occupied on the border, unknown in the top-right corner, free elsewhere."""
    if col in (0, WIDTH - 1) or row in (0, HEIGHT - 1):
        return "occupied"
    if col > 30 and row < 8:
        return "unknown"
    return "free"


def write_map(folder, name, render=True):
    """NAME.pgm + NAME.yaml (map_server), and NAME.png in io.map_writer's colours."""
    os.makedirs(folder, exist_ok=True)
    grey = {"occupied": 0, "free": 254, "unknown": 205}
    pixels = bytes(grey[cell_class(c, r)] for r in range(HEIGHT) for c in range(WIDTH))
    with open(os.path.join(folder, name + ".pgm"), "wb") as f:
        f.write(b"P5\n# fixture\n%d %d\n255\n" % (WIDTH, HEIGHT) + pixels)
    with open(os.path.join(folder, name + ".yaml"), "w") as f:
        f.write(f"image: {name}.pgm\nmode: trinary\nresolution: {RES}\n"
                f"origin: [{ORIGIN[0]}, {ORIGIN[1]}, 0]\nnegate: 0\n"
                "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    if render:
        colour = {"occupied": (255, 255, 255), "free": (40, 40, 40), "unknown": (128, 128, 128)}
        with open(os.path.join(folder, name + ".png"), "wb") as f:
            f.write(png_rgb(WIDTH, HEIGHT, lambda c, r: colour[cell_class(c, r)]))


def write_trajectory(path, poses=200):
    """A square loop from (0, 0) through (2, 0), (2, 2), (0, 2), as TUM lines."""
    corners = [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0), (0.0, 0.0)]
    lines = ["# t x y z qx qy qz qw"]
    per_side = poses // 4
    for side in range(4):
        (x0, y0), (x1, y1) = corners[side], corners[side + 1]
        for i in range(per_side):
            u = i / per_side
            t = side * per_side + i
            lines.append(f"{t * 0.1:.3f} {x0 + u * (x1 - x0):.4f} {y0 + u * (y1 - y0):.4f} "
                         "0 0 0 0 1")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def metric_values(variants, seed):
    base = {"laser": 0.70, "fused": 0.85, "stereo": 0.60}[variants["map"]]
    bonus = 0.05 if variants["matcher"] == "sgbm" else 0.0
    return {"eval.detection_rate": round(base + bonus + 0.01 * seed, 4),
            "eval.iou": round(base - 0.2 + 0.02 * seed, 4)}


def make_sweep(folder):
    """A sweep folder; returns the runs as written (dicts)."""
    os.makedirs(folder)
    db = sqlite3.connect(os.path.join(folder, "sweep.db"))
    db.execute("CREATE TABLE sweep(name TEXT, file TEXT, base TEXT, axes TEXT, datasets TEXT)")
    # extra_column and the notes table: the reader takes columns by name, ignores the rest.
    db.execute("""CREATE TABLE runs(key TEXT PRIMARY KEY, point TEXT, variants TEXT,
                  dataset TEXT, seed INTEGER, overrides TEXT, strata_version TEXT, plugins TEXT,
                  exit_code INTEGER, error TEXT, wall_seconds REAL, peak_rss_mb REAL,
                  run_dir TEXT, finished TEXT, metrics TEXT, extra_column TEXT)""")
    db.execute("CREATE TABLE values_(key TEXT, name TEXT, kind TEXT, value REAL)")
    db.execute("CREATE TABLE notes(text TEXT)")
    db.execute("INSERT INTO sweep VALUES (?, ?, ?, ?, ?)",
               ("matcher-by-map", "sweeps/matcher_by_map.yaml", "pipelines/paper_2p5d.yaml",
                json.dumps(AXES), json.dumps([DATASET])))
    runs = []
    # Inserted seed-major and in reverse, so that the report's own order is what the test sees.
    points = [{"matcher": m, "map": p} for m in AXES[0]["variants"] for p in AXES[1]["variants"]]
    for seed in reversed(SEEDS):
        for n, variants in reversed(list(enumerate(points))):
            point = ",".join(f"{a['name']}={variants[a['name']]}" for a in AXES)
            key = f"k{n}s{seed}"
            failed = variants == FAILED_POINT
            run_dir = f"runs/{key}"
            metrics = {} if failed else metric_values(variants, seed)
            run = {"key": key, "point": point, "variants": variants, "seed": seed,
                   "failed": failed, "run_dir": run_dir, "metrics": metrics,
                   "wall_seconds": 10.0 + n + 0.5 * seed, "peak_rss_mb": 200.0 + 10 * n}
            runs.append(run)
            db.execute("INSERT INTO runs VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                       (key, point, json.dumps(variants), DATASET, seed,
                        json.dumps([f"depth.matcher={variants['matcher']}"]), "0.6.0",
                        json.dumps({"strata-slam": "0.6.0"}), 1 if failed else 0,
                        FAILED_ERROR if failed else "", run["wall_seconds"],
                        run["peak_rss_mb"], run_dir, "2024-05-01T12:00:00Z",
                        json.dumps(metrics), "ignored"))
            for name, value in metrics.items():
                db.execute("INSERT INTO values_ VALUES (?,?,?,?)", (key, name, "metric", value))
            db.execute("INSERT INTO values_ VALUES (?,?,?,?)", (key, "slam.scans", "counter", 1234))
            db.execute("INSERT INTO values_ VALUES (?,?,?,?)", (key, "slam", "busy", 3.2))
            db.execute("INSERT INTO values_ VALUES (?,?,?,?)",
                       (key, "wall_seconds", "run", run["wall_seconds"]))
            if failed:
                continue  # a failed point leaves no run folder
            rd = os.path.join(folder, run_dir)
            write_map(os.path.join(rd, "maps"), "fused_map")
            write_trajectory(os.path.join(rd, "slam.tum"))
            with open(os.path.join(rd, "metrics.json"), "w") as f:
                json.dump({"pipeline": "paper-2p5d", "exit_code": 0, "metrics": metrics}, f)
    db.commit()
    db.close()
    return runs


def make_run(folder):
    """A run folder as `strata run --out DIR --metrics DIR/metrics.json` leaves it."""
    os.makedirs(folder)
    write_map(os.path.join(folder, "maps"), "laser_map")
    write_map(folder, "ground_truth", render=False)  # only the PGM: drawn as a grey PNG
    write_trajectory(os.path.join(folder, "trajectory.tum"))
    with open(os.path.join(folder, "eval_fused.json"), "w") as f:
        json.dump({"detection_rate": 0.887}, f)
    with open(os.path.join(folder, "metrics.json"), "w") as f:
        json.dump({
            "strata_version": "0.6.0", "pipeline": "paper-2p5d",
            "file": "pipelines/paper_2p5d.yaml", "overrides": ["slam.type=slam.icp"],
            "plugins": {"strata-slam": "0.6.0"}, "exit_code": 0, "partial": False, "error": "",
            "events": 1234, "wall_seconds": 12.3, "peak_rss_mb": 250.1,
            "metrics": {"eval_fused.detection_rate": 0.887, "eval_fused.iou": 0.61},
            "counters": {"slam.scans": 1234, "laser_map.scans_inserted": 1200},
            "busy_seconds": {"slam": 3.2, "depth": 5.1},
            "stages": [{"id": "slam", "type": "slam.correlative", "received": 10, "emitted": 10,
                        "busy_seconds": 3.2, "counters": {"scans": 1234}, "metrics": {}}]}, f)


def fixtures(root):
    """Builds (once per process) the sweep and run folders under root; returns their paths."""
    sweep, run = os.path.join(root, "sweep"), os.path.join(root, "run")
    if not os.path.isdir(sweep):
        if os.path.isdir(root):
            shutil.rmtree(root)
        os.makedirs(root)
        make_sweep(sweep)
        make_run(run)
    return sweep, run


def run_tool(*args, env=None):
    return subprocess.run([TOOL, *args], capture_output=True, text=True, timeout=60,
                          env={**os.environ, **(env or {})})


def page_model(page):
    """The JSON blob of a page."""
    m = re.search(r'<script type="application/json" id="report-data">(.*?)</script>', page, re.S)
    assert m, "no report-data blob in the page"
    return json.loads(m.group(1))


def external_references(page):
    """Every attribute or CSS reference that would load something from outside the file."""
    patterns = [r"<script[^>]*\bsrc\s*=", r"<link\b[^>]*>", r"<(?:img|iframe|embed|source)\b[^>]*"
                r"\bsrc\s*=\s*[\"']?\s*(?!data:)", r"\b(?:src|href)\s*=\s*[\"']?\s*(?:https?:)?//",
                r"url\(\s*[\"']?\s*(?:https?:)?//", r"@import"]
    return [m.group(0) for p in patterns for m in re.finditer(p, page, re.I)]


# --- The command line ------------------------------------------------------------------------

class CliTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.sweep_dir, cls.run_dir = fixtures(os.path.join(OUT, "fixtures"))

    def report(self, folder, *extra, env=None):
        result = run_tool("report", folder, *extra, env=env)
        self.assertEqual(result.returncode, 0, result.stderr)
        return result

    def test_sweep_page(self):
        self.report(self.sweep_dir)
        with open(os.path.join(self.sweep_dir, "report.html"), encoding="utf-8") as f:
            page = f.read()
        self.assertEqual(external_references(page), [])
        self.assertNotIn("</script", page.split('id="report-data">')[1].split("</script>")[0])
        model = page_model(page)
        self.assertEqual(model["kind"], "sweep")
        self.assertEqual(model["title"], "matcher-by-map")
        self.assertEqual(model["axes"], AXES)
        self.assertEqual(model["datasets"], [DATASET])
        self.assertEqual(model["versions"], ["0.6.0"])
        self.assertEqual(model["metrics"], METRICS)
        self.assertEqual(model["counters"], ["slam.scans"])
        self.assertEqual(model["busy"], ["slam"])
        runs = model["runs"]
        self.assertEqual(len(runs), 12)
        # Sorted by the axes' variant order, then seed.
        self.assertEqual([(r["variants"]["matcher"], r["variants"]["map"], r["seed"]) for r in runs],
                         [(m, p, s) for m in AXES[0]["variants"] for p in AXES[1]["variants"]
                          for s in SEEDS])
        failed = [r for r in runs if r["exit_code"] != 0]
        self.assertEqual(len(failed), 2)
        self.assertTrue(all(r["error"] == FAILED_ERROR and r["metrics"] == {} for r in failed))
        self.assertEqual(runs[0]["counters"], {"slam.scans": 1234})
        self.assertEqual(runs[0]["metrics"], metric_values(runs[0]["variants"], 1))
        # Pictures: one run per point, the first seed; the failed point has no folder.
        pictured = [r for r in runs if r["pictured"]]
        self.assertEqual([r["seed"] for r in pictured], [1] * 5)
        self.assertEqual(len(model["pictures"]), 5)
        self.assertTrue(all(p["file"] == "maps/fused_map.png" for p in model["pictures"]))
        self.assertTrue(all(p["uri"].startswith("data:image/png;base64,")
                            for p in model["pictures"]))
        self.assertEqual(len(model["overlays"]), 5)
        overlay = model["overlays"][0]
        self.assertIsNotNone(overlay["picture"])  # the render, not a second copy
        self.assertEqual((overlay["width"], overlay["height"], overlay["resolution"]),
                         (WIDTH, HEIGHT, RES))
        self.assertEqual(overlay["origin"], [ORIGIN[0], ORIGIN[1], 0])
        self.assertEqual(overlay["trajectories"][0]["points"][0], [0, 0])
        self.assertEqual(model["notes"], [])
        self.assertFalse([n for n in os.listdir(self.sweep_dir) if n.startswith(".report.html")])

    def test_minimal_sweep(self):
        """No sweep or values_ table, NULLs in a run: the axes come from the runs, the
        counters from the run folder's metrics.json."""
        folder = os.path.join(tempfile.mkdtemp(dir=OUT), "minimal")
        os.makedirs(os.path.join(folder, "r1"))
        with open(os.path.join(folder, "r1", "metrics.json"), "w") as f:
            json.dump({"counters": {"slam.scans": 7}, "busy_seconds": {"slam": 0.5}}, f)
        db = sqlite3.connect(os.path.join(folder, "sweep.db"))
        db.execute("CREATE TABLE runs(key TEXT, point TEXT, variants TEXT, dataset TEXT, "
                   "seed INTEGER, exit_code INTEGER, error TEXT, run_dir TEXT, metrics TEXT)")
        db.execute("INSERT INTO runs VALUES ('a', 'm=x', '{\"m\": \"x\"}', 'd', NULL, 0, '', "
                   "'r1', '{\"e.r\": 0.5, \"e.nan\": null}')")
        db.execute("INSERT INTO runs VALUES ('b', 'm=y', '{\"m\": \"y\"}', 'd', 3, NULL, NULL, "
                   "NULL, NULL)")
        db.commit()
        db.close()
        self.report(folder + "/")  # a trailing slash: the title is still the folder's name
        with open(os.path.join(folder, "report.html"), encoding="utf-8") as f:
            model = page_model(f.read())
        self.assertEqual(model["title"], "minimal")
        self.assertEqual(model["axes"], [{"name": "m", "variants": ["x", "y"]}])
        self.assertEqual(model["metrics"], ["e.r"])
        a, b = model["runs"]
        self.assertEqual((a["counters"], a["busy"], a["seed"]), ({"slam.scans": 7}, {"slam": 0.5},
                                                                 None))
        self.assertEqual((b["exit_code"], b["error"], b["metrics"], b["seed"]), (None, "", {}, 3))

    def test_bad_json_column(self):
        folder = tempfile.mkdtemp(dir=OUT)
        db = sqlite3.connect(os.path.join(folder, "sweep.db"))
        db.execute("CREATE TABLE runs(key TEXT, metrics TEXT)")
        db.execute("INSERT INTO runs VALUES ('k1', '{broken')")
        db.commit()
        db.close()
        self.assertInputError(run_tool("report", folder), "sweep.db", "k1", "metrics", "not JSON")

    def test_run_page(self):
        out = os.path.join(OUT, "run-page.html")
        result = self.report(self.run_dir, "-o", out)
        self.assertIn("wrote", result.stdout)
        self.assertFalse(os.path.exists(os.path.join(self.run_dir, "report.html")))
        with open(out, encoding="utf-8") as f:
            page = f.read()
        self.assertEqual(external_references(page), [])
        model = page_model(page)
        self.assertEqual(model["kind"], "run")
        self.assertEqual(model["title"], "paper-2p5d")
        self.assertEqual(model["overrides"], ["slam.type=slam.icp"])
        self.assertEqual(model["metrics"], ["eval_fused.detection_rate", "eval_fused.iou"])
        self.assertEqual(model["counters"], ["laser_map.scans_inserted", "slam.scans"])
        self.assertEqual(model["busy"], ["depth", "slam"])
        self.assertEqual([p["file"] for p in model["pictures"]], ["maps/laser_map.png"])
        overlays = {o["map"]: o for o in model["overlays"]}
        self.assertEqual(sorted(overlays), ["ground_truth.yaml", "maps/laser_map.yaml"])
        self.assertIsNone(overlays["ground_truth.yaml"]["picture"])
        self.assertTrue(overlays["ground_truth.yaml"]["uri"].startswith("data:image/png;base64,"))

    def test_without_the_subcommand_name(self):
        out = os.path.join(OUT, "bare.html")
        result = run_tool(self.run_dir, "--output", out)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertTrue(os.path.isfile(out))

    def assertInputError(self, result, *words):
        self.assertEqual(result.returncode, 2, result.stderr)
        lines = result.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, result.stderr)
        self.assertTrue(lines[0].startswith("strata: error: "), lines[0])
        for word in words:
            self.assertIn(word, lines[0])

    def test_missing_folder(self):
        self.assertInputError(run_tool("report", "/nonexistent"), "no such folder", "/nonexistent")

    def test_folder_without_a_run_or_a_sweep(self):
        empty = tempfile.mkdtemp(dir=OUT)
        self.assertInputError(run_tool("report", empty), "sweep.db", "metrics.json")

    def test_broken_inputs(self):
        broken = tempfile.mkdtemp(dir=OUT)
        with open(os.path.join(broken, "sweep.db"), "wb") as f:
            f.write(b"this is not SQLite " * 64)
        self.assertInputError(run_tool("report", broken), "sweep.db")
        broken = tempfile.mkdtemp(dir=OUT)
        with open(os.path.join(broken, "metrics.json"), "w") as f:
            f.write("{not json")
        self.assertInputError(run_tool("report", broken), "metrics.json", "not JSON")

    def test_chartjs_missing(self):
        result = run_tool("report", self.run_dir, "-o", os.path.join(OUT, "none.html"),
                          env={"STRATA_CHARTJS": "/nonexistent/chart.js"})
        self.assertEqual(result.returncode, 1, result.stderr)
        self.assertEqual(len(result.stderr.strip().splitlines()), 1, result.stderr)
        self.assertIn("libjs-chart.js", result.stderr)
        self.assertIn("STRATA_CHARTJS", result.stderr)
        self.assertFalse(os.path.exists(os.path.join(OUT, "none.html")))


# --- Headless Chromium -----------------------------------------------------------------------

def find_chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


class BrowserTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.chromium = find_chromium()
        cls.sweep_dir, cls.run_dir = fixtures(os.path.join(OUT, "fixtures"))
        for folder in (cls.sweep_dir, cls.run_dir):
            result = run_tool("report", folder)
            assert result.returncode == 0, result.stderr

    def chromium_run(self, *args):
        profile = tempfile.mkdtemp(dir=OUT, prefix="chromium-profile-")
        command = [self.chromium, "--headless", "--no-sandbox", "--disable-gpu",
                   "--disable-dev-shm-usage", "--no-first-run", "--no-default-browser-check",
                   "--disable-extensions", "--hide-scrollbars", f"--user-data-dir={profile}",
                   "--enable-logging=stderr", "--v=0", "--virtual-time-budget=10000", *args]
        try:
            return subprocess.run(command, capture_output=True, text=True, timeout=90)
        finally:
            shutil.rmtree(profile, ignore_errors=True)

    def verdict(self, page):
        """The page's self-test verdict, and Chromium's run."""
        result = self.chromium_run("--dump-dom", "file://" + os.path.abspath(page) + "#selftest")
        self.assertEqual(result.returncode, 0, result.stderr[-2000:])
        # The element is the last thing the page names so (its inlined script names it too).
        start = result.stdout.rfind('<pre id="selftest"')
        m = re.compile(r'<pre id="selftest">(.+?)</pre>', re.S).match(result.stdout, start)
        self.assertTrue(start >= 0 and m, "no verdict in the page; stderr:\n" +
                        result.stderr[-2000:])
        return json.loads(html.unescape(m.group(1))), result

    def check_page(self, folder, name, expected_charts, expected_overlays, failed_rows):
        verdict, result = self.verdict(os.path.join(folder, "report.html"))
        with open(os.path.join(OUT, f"{name}-verdict.json"), "w") as f:
            json.dump(verdict, f, indent=1)
        self.assertEqual(verdict["errors"], [])
        self.assertEqual(len(verdict["charts"]), expected_charts)
        for chart in verdict["charts"]:
            self.assertTrue(chart["drawn"], chart)
        self.assertTrue(verdict["table"]["ascending"], verdict["table"])
        self.assertTrue(verdict["table"]["descending"], verdict["table"])
        self.assertEqual(verdict["pictures"]["loaded"], verdict["pictures"]["count"])
        self.assertEqual(len(verdict["overlays"]), expected_overlays)
        for overlay in verdict["overlays"]:
            self.assertTrue(overlay["drawn"], overlay)
            self.assertTrue(all(n > 0 for n in overlay["trajectory_pixels"]), overlay)
        self.assertEqual(len(verdict["table"]["failed"]), failed_rows)
        for row in verdict["table"]["failed"]:
            self.assertEqual(row["error"], FAILED_ERROR)
        self.assertTrue(verdict["ok"], verdict)
        # Chromium logs the page's console on stderr, every level as INFO:CONSOLE, so the
        # verdict's errors (window.onerror, console.error) are the check; this one catches
        # what came before the page's hooks or after the verdict.
        console = [line for line in result.stderr.splitlines()
                   if ":CONSOLE" in line and re.search(r"uncaught|error", line, re.I)]
        self.assertEqual(console, [])
        return verdict

    def screenshot(self, folder, name):
        shot = os.path.join(OUT, f"{name}.png")
        url = "file://" + os.path.abspath(os.path.join(folder, "report.html"))
        result = self.chromium_run(f"--screenshot={shot}", "--window-size=1400,2000", url)
        self.assertEqual(result.returncode, 0, result.stderr[-2000:])
        with open(shot, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        artifacts = os.environ.get("STRATA_ARTIFACTS_DIR")
        if artifacts:
            os.makedirs(artifacts, exist_ok=True)
            shutil.copy(shot, os.path.join(artifacts, f"report-{name}.png"))

    def test_sweep_page(self):
        verdict = self.check_page(self.sweep_dir, "sweep", expected_charts=2 * len(METRICS),
                                  expected_overlays=5, failed_rows=2)
        self.assertEqual(verdict["table"]["rows"], 12)
        self.screenshot(self.sweep_dir, "sweep")

    def test_selftest_fails_on_errors(self):
        """The verdict can fail: a Chart.js that throws leaves an error and no chart."""
        broken = os.path.join(OUT, "broken-chart.js")
        with open(broken, "w") as f:
            f.write('throw new Error("broken chart.js");\n')
        page = os.path.join(OUT, "broken.html")
        result = run_tool("report", self.run_dir, "-o", page, env={"STRATA_CHARTJS": broken})
        self.assertEqual(result.returncode, 0, result.stderr)
        verdict, _ = self.verdict(page)
        self.assertFalse(verdict["ok"])
        self.assertTrue(any("broken chart.js" in e for e in verdict["errors"]), verdict["errors"])
        self.assertTrue(any("Chart.js did not load" in e for e in verdict["errors"]),
                        verdict["errors"])

    def test_run_page(self):
        verdict = self.check_page(self.run_dir, "run", expected_charts=1, expected_overlays=2,
                                  failed_rows=0)
        self.assertEqual(verdict["table"]["rows"], 1)
        self.screenshot(self.run_dir, "run")


def main():
    global TOOL, OUT
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tool", required=True, help="bin/strata-report")
    parser.add_argument("--out", required=True, help="folder for fixtures, pages, screenshots")
    args, rest = parser.parse_known_args()
    TOOL, OUT = os.path.abspath(args.tool), os.path.abspath(args.out)
    if os.path.isdir(OUT):
        shutil.rmtree(OUT)
    os.makedirs(OUT)
    if any(name.startswith("BrowserTest") for name in rest) and not find_chromium():
        if os.environ.get("CI"):
            print("FAIL: chromium is not installed (Debian package chromium) and CI is set",
                  file=sys.stderr)
            return 1
        print("SKIP: chromium is not installed (Debian package chromium)", file=sys.stderr)
        return 77
    program = unittest.main(argv=[sys.argv[0], *rest], exit=False, verbosity=2)
    return 0 if program.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
