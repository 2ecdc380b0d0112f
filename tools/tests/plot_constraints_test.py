#!/usr/bin/env python3
"""tools/plot_constraints.py on a tiny map: PNG size, colours where the edges run, errors.

Standard library only; runs the tool as a subprocess and decodes its PNG with zlib.
"""

import os
import struct
import subprocess
import sys
import tempfile
import unittest
import zlib

TOOL = os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "plot_constraints.py")

# The map: 20 x 10 cells of 0.25 m, origin (-2.5, -1.25), so that with scale 2 a pixel is
# 0.125 m and the node positions below fall on pixel centres (all binary fractions: no rounding).
WIDTH, HEIGHT, RES, ORIGIN = 20, 10, 0.25, (-2.5, -1.25)
SCALE = 2  # the default for a map under 400 cells


def world(px, py):
    """The world point drawn at the continuous pixel coordinates (px, py), scale 2."""
    return px * RES / SCALE + ORIGIN[0], (HEIGHT - py / SCALE) * RES + ORIGIN[1]


# Node pixel centres: a rectangle 0 (bottom-left), 1 (bottom-right), 2 (top-right), 3 (top-left).
NODE_PIXELS = [(5.5, 15.5), (35.5, 15.5), (35.5, 5.5), (5.5, 5.5)]


def pgm(occupied=(), unknown=()):
    """A P5 map: free (254) but for the given (col, row) cells; row 0 is the top."""
    pixels = bytearray([254] * (WIDTH * HEIGHT))
    for col, row in occupied:
        pixels[row * WIDTH + col] = 0
    for col, row in unknown:
        pixels[row * WIDTH + col] = 205
    return b"P5\n# written by the test\n%d %d\n255\n" % (WIDTH, HEIGHT) + bytes(pixels)


YAML = ("image: tiny.pgm\nmode: trinary\nresolution: 0.25\norigin: [-2.5, -1.25, 0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")


def constraints(extra_nodes=(), extra_edges=()):
    lines = ["# slam.pose_graph constraints: edge KIND A B STAMP_A STAMP_B X Y THETA SIGMA_XY "
             "SIGMA_THETA ACTIVE; node I STAMP X Y THETA"]
    edges = [("sequential", 0, 1, 1), ("sequential", 1, 2, 1), ("sequential", 2, 3, 1),
             ("loop", 3, 0, 1),   # accepted: the left side, x = 5.5
             ("loop", 1, 3, 0)]   # rejected: the diagonal, through (20.5, 10.5)
    for kind, a, b, active in edges + list(extra_edges):
        lines.append(f"edge {kind} {a} {b} {a}.0 {b}.0 0.1 0.0 0.0 0.01 0.001 {active}")
    nodes = [world(*p) for p in NODE_PIXELS] + list(extra_nodes)
    for i, (x, y) in enumerate(nodes):
        lines.append(f"node {i} {i}.0 {x:.6f} {y:.6f} 0.000000")
    return "\n".join(lines) + "\n"


def read_png(path):
    """(width, height, rows of (r, g, b)) of an 8-bit RGB PNG with filter 0 rows."""
    with open(path, "rb") as f:
        data = f.read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "no PNG signature"
    pos, chunks = 8, {}
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])
        assert zlib.crc32(kind + body) & 0xFFFFFFFF == crc, f"bad CRC in {kind}"
        chunks.setdefault(kind, b"")
        chunks[kind] += body
        pos += 12 + length
    width, height, depth, colour, comp, filt, interlace = struct.unpack(">IIBBBBB",
                                                                      chunks[b"IHDR"])
    assert (depth, colour, comp, filt, interlace) == (8, 2, 0, 0, 0)
    assert b"IEND" in chunks
    raw = zlib.decompress(chunks[b"IDAT"])
    stride = width * 3
    assert len(raw) == height * (stride + 1)
    rows = []
    for y in range(height):
        line = raw[y * (stride + 1):(y + 1) * (stride + 1)]
        assert line[0] == 0, "a row's filter is not 0"
        rows.append([tuple(line[1 + 3 * x:4 + 3 * x]) for x in range(width)])
    return width, height, rows


def is_blue(p):
    return p[2] > 150 and p[0] < 80 and p[1] < 80


def is_green(p):
    return p[1] > 120 and p[0] < 80 and p[2] < 80


def is_red(p):
    return p[0] > 150 and p[1] < 80 and p[2] < 80


def is_grey(p, low, high):
    return p[0] == p[1] == p[2] and low <= p[0] <= high


class PlotConstraintsTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name
        self.yaml = self.write("tiny.yaml", YAML)
        # Occupied: the top-left cell and the bottom-right one; unknown: (10, 1).
        self.write("tiny.pgm", pgm(occupied=[(0, 0), (19, 9)], unknown=[(10, 1)]), binary=True)
        self.constraints = self.write("constraints.txt", constraints())
        self.out = os.path.join(self.dir, "out.png")

    def tearDown(self):
        self.tmp.cleanup()

    def write(self, name, text, binary=False):
        path = os.path.join(self.dir, name)
        with open(path, "wb" if binary else "w") as f:
            f.write(text)
        return path

    def run_tool(self, *args):
        return subprocess.run([sys.executable, TOOL, *args], capture_output=True, text=True,
                              timeout=60)

    def test_draws_edges_over_the_map(self):
        r = self.run_tool(self.yaml, self.constraints, self.out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stderr, "")
        summary = r.stdout.strip()
        self.assertEqual(len(summary.splitlines()), 1, summary)
        self.assertIn("3 sequential", summary)
        self.assertIn("1 accepted", summary)
        self.assertIn("1 rejected", summary)
        self.assertIn(self.out, summary)

        width, height, px = read_png(self.out)
        self.assertEqual((width, height), (WIDTH * SCALE, HEIGHT * SCALE))
        # Sequential edges 0-1 (row 15) and 1-2 (column 35): blue.
        self.assertTrue(is_blue(px[15][20]), px[15][20])
        self.assertTrue(is_blue(px[10][35]), px[10][35])
        self.assertTrue(is_blue(px[5][20]), px[5][20])  # 2-3
        # The accepted loop 3-0 (column 5): green; the rejected 1-3 (a diagonal): red.
        self.assertTrue(is_green(px[10][5]), px[10][5])
        self.assertTrue(is_red(px[10][20]), px[10][20])
        # The map: occupied cells dark (image row 0 is the top), free light, unknown mid grey.
        for x, y in [(0, 0), (1, 1), (38, 18), (39, 19)]:
            self.assertTrue(is_grey(px[y][x], 0, 80), (x, y, px[y][x]))
        self.assertTrue(is_grey(px[0][38], 200, 255), px[0][38])  # free: top-right
        self.assertTrue(is_grey(px[19][0], 200, 255), px[19][0])  # free: bottom-left
        self.assertTrue(is_grey(px[8][25], 200, 255), px[8][25])
        self.assertTrue(is_grey(px[2][20], 100, 160), px[2][20])  # unknown cell (10, 1)
        self.assertTrue(is_grey(px[3][21], 100, 160), px[3][21])

    def test_scale_and_legend(self):
        r = self.run_tool(self.yaml, self.constraints, self.out, "--scale", "5")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("scale 5", r.stdout)
        width, height, px = read_png(self.out)
        self.assertEqual((width, height), (100, 50))
        # The legend's swatches at the top-left: blue, green, red.
        self.assertTrue(is_blue(px[6][6]), px[6][6])
        self.assertTrue(is_green(px[6][18]), px[6][18])
        self.assertTrue(is_red(px[6][30]), px[6][30])
        # The sequential edge 0-1 at y = 15.5 px at scale 2: 38.75 at scale 5.
        self.assertTrue(is_blue(px[38][50]), px[38][50])
        r = self.run_tool(self.yaml, self.constraints, self.out, "--scale", "5", "--no-legend")
        self.assertEqual(r.returncode, 0, r.stderr)
        _, _, px = read_png(self.out)
        self.assertTrue(is_grey(px[6][18], 200, 255), px[6][18])

    def test_nodes_off_the_map_are_clipped(self):
        self.write("constraints.txt", constraints(
            extra_nodes=[(100.0, 0.5625), (-50.0, -50.0), (-40.0, 60.0)],
            extra_edges=[("sequential", 3, 4, 1), ("loop", 5, 6, 1)]))
        r = self.run_tool(self.yaml, self.constraints, self.out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("4 sequential", r.stdout)
        self.assertIn("1 off the map", r.stdout)  # 5-6 misses the map
        width, height, px = read_png(self.out)
        self.assertEqual((width, height), (40, 20))
        # 3-4 runs along row 5 from node 3 to the right border.
        self.assertTrue(is_blue(px[5][39]), px[5][39])

    def test_origin_yaw(self):
        # The map's frame turned by 90 degrees: map u runs along world +y, v along world -x.
        self.write("tiny.yaml", YAML.replace("[-2.5, -1.25, 0]", "[1.0, 2.0, 1.5707963267948966]"))

        def rotated(px, py):
            u, v = px * RES / SCALE, (HEIGHT - py / SCALE) * RES
            return 1.0 - v, 2.0 + u

        text = "\n".join(["# constraints",
                          "edge sequential 0 1 0.0 1.0 0.1 0.0 0.0 0.01 0.001 1",
                          "node 0 0.0 %.6f %.6f 0.0" % rotated(5.5, 15.5),
                          "node 1 1.0 %.6f %.6f 0.0" % rotated(35.5, 15.5)]) + "\n"
        self.write("constraints.txt", text)
        r = self.run_tool(self.yaml, self.constraints, self.out)
        self.assertEqual(r.returncode, 0, r.stderr)
        _, _, px = read_png(self.out)
        self.assertTrue(is_blue(px[15][20]), px[15][20])
        self.assertTrue(is_grey(px[5][20], 200, 255), px[5][20])

    def test_p2_and_negate(self):
        # A plain PGM, negated: 255 is occupied.
        pixels = [[0] * WIDTH for _ in range(HEIGHT)]
        pixels[0][0] = 255
        text = "P2\n%d %d\n255\n" % (WIDTH, HEIGHT) + "\n".join(
            " ".join(str(v) for v in row) for row in pixels) + "\n"
        self.write("tiny.pgm", text)
        self.write("tiny.yaml", YAML.replace("negate: 0", "negate: 1"))
        r = self.run_tool(self.yaml, self.constraints, self.out)
        self.assertEqual(r.returncode, 0, r.stderr)
        _, _, px = read_png(self.out)
        self.assertTrue(is_grey(px[0][0], 0, 80), px[0][0])
        self.assertTrue(is_grey(px[19][39], 200, 255), px[19][39])

    def assert_error(self, r, *fragments):
        self.assertEqual(r.returncode, 2, (r.stdout, r.stderr))
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        for fragment in fragments:
            self.assertIn(fragment, r.stderr)
        self.assertFalse(os.path.exists(self.out))

    def test_malformed_constraints_line(self):
        lines = constraints().splitlines()
        lines[2] = "edge loop 0 x 0.0 1.0 0.1 0.0 0.0 0.01 0.001 1"  # line 3
        self.write("constraints.txt", "\n".join(lines) + "\n")
        self.assert_error(self.run_tool(self.yaml, self.constraints, self.out),
                          self.constraints + ":3:", "B is not a node index")

    def test_other_malformed_lines(self):
        for bad, message in [("edge loop 0 1 0.0 1.0 0.1 0.0 0.0 0.01 0.001 2", "ACTIVE"),
                             ("edge odd 0 1 0.0 1.0 0.1 0.0 0.0 0.01 0.001 1", "kind"),
                             ("edge loop 0 1 0.0 1.0 0.1", "12 fields"),
                             ("node 9 0.0 nan 0.0 0.0", "not finite"),
                             ("vertex 1 2 3", "expected an 'edge' or 'node' line")]:
            with self.subTest(bad=bad):
                self.write("constraints.txt", constraints() + bad + "\n")
                line = len(constraints().splitlines()) + 1
                self.assert_error(self.run_tool(self.yaml, self.constraints, self.out),
                                  f"{self.constraints}:{line}:", message)

    def test_edge_to_a_missing_node(self):
        self.write("constraints.txt", constraints(extra_edges=[("loop", 0, 7, 1)]))
        self.assert_error(self.run_tool(self.yaml, self.constraints, self.out),
                          f"{self.constraints}:7:", "node 7")

    def test_missing_files(self):
        missing = os.path.join(self.dir, "nowhere.txt")
        self.assert_error(self.run_tool(self.yaml, missing, self.out), missing)
        missing = os.path.join(self.dir, "nowhere.yaml")
        self.assert_error(self.run_tool(missing, self.constraints, self.out), missing)
        os.remove(os.path.join(self.dir, "tiny.pgm"))
        self.assert_error(self.run_tool(self.yaml, self.constraints, self.out), "tiny.pgm")

    def test_map_yaml_without_image(self):
        self.write("tiny.yaml", YAML.replace("image: tiny.pgm\n", ""))
        self.assert_error(self.run_tool(self.yaml, self.constraints, self.out), "image")

    def test_bad_scale(self):
        self.assert_error(self.run_tool(self.yaml, self.constraints, self.out, "--scale", "0"),
                          "--scale")


if __name__ == "__main__":
    unittest.main()
