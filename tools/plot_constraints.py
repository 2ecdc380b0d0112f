#!/usr/bin/env python3
"""Draw a SLAM pose graph's constraints over its occupancy map, as a PNG.

    tools/plot_constraints.py MAP.yaml CONSTRAINTS.txt OUT.png [--scale N] [--no-legend]

MAP.yaml is a ROS map_server map (keys image, resolution, origin [x, y, yaw], negate,
occupied_thresh, free_thresh, mode), as io.map_writer writes it; its image is a PGM, binary
(P5) or plain (P2), whose row 0 is the top of the map (the highest y), as map_server reads it.
CONSTRAINTS.txt is what slam.pose_graph writes with its `constraints` param:

    # comment lines (the first line is one)
    edge KIND A B STAMP_A STAMP_B X Y THETA SIGMA_XY SIGMA_THETA ACTIVE
    node I STAMP X Y THETA

KIND is `sequential` or `loop`, A and B are node indices, ACTIVE is 0 or 1; the node lines are
the optimised poses in the map frame (metres, radians). Only the node positions are drawn: each
edge is a straight line from node A's position to node B's.

The picture:
  * the map in grey, as map_server classifies its cells: occupied dark, free light, unknown mid
    grey (mode scale: the cells between the thresholds in greys between free and occupied);
  * accepted loop closures (loop, ACTIVE 1) in green, then rejected ones (loop, ACTIVE 0) in
    red over them, then the node path (the sequential edges) in blue on top, so that the path
    stays visible under many closures;
  * lines are one pixel wide and clipped at the map's border (nodes off the map are fine);
  * a legend, unless --no-legend: a strip of three colour swatches at the top-left, from left to
    right blue (path: sequential edges), green (accepted loop closures), red (rejected loop
    closures). It is left out where the image is under 80 x 40 pixels, as it would cover much of
    the map.

--scale N (a positive integer) draws each map cell as N x N pixels; by default 2 where the map
is under 400 cells both ways, else 1.

Standard library only (zlib + struct write the PNG: 8-bit RGB, filter 0 on every row).
Exit status: 0 on success, with one summary line on stdout (edge counts and the output path);
2 on a missing or unreadable file, a malformed line (named as file:line), a map YAML without
`image` or a bad PGM, with one line on stderr.
"""

import argparse
import math
import os
import struct
import sys
import zlib

BLUE = (0, 0, 255)
GREEN = (0, 170, 0)
RED = (255, 0, 0)
OCCUPIED_GREY = 40
FREE_GREY = 245
UNKNOWN_GREY = 128
LEGEND_MIN_SIZE = (80, 40)  # width, height in pixels
MAX_PIXELS = 200_000_000  # of the output image: a guard against a --scale too large


class ToolError(Exception):
    """A problem with the input: reported on one line, exit status 2."""


# ---------------------------------------------------------------------------------------------
# map_server YAML (the flat subset map_server maps use)


def _strip_comment(line):
    """The line without a trailing `# comment` (a '#' inside quotes is kept)."""
    quote = None
    for i, ch in enumerate(line):
        if quote:
            if ch == "\\" and quote == '"':
                continue
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or line[i - 1] in " \t"):
            return line[:i]
    return line


def _scalar(text):
    text = text.strip()
    if len(text) >= 2 and text[0] == text[-1] == '"':
        out, i, body = [], 0, text[1:-1]
        while i < len(body):
            if body[i] == "\\" and i + 1 < len(body):
                i += 1
            out.append(body[i])
            i += 1
        return "".join(out)
    if len(text) >= 2 and text[0] == text[-1] == "'":
        return text[1:-1].replace("''", "'")
    return text


def read_map_yaml(path):
    """The YAML's top-level keys: {key: (value, line)}; a list value is a list of strings."""
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise ToolError(f"{path}: cannot read: {e.strerror}") from None
    except UnicodeDecodeError:
        raise ToolError(f"{path}: not a text file") from None
    keys = {}
    pending = None  # a key with an empty value: a block list may follow
    for number, raw in enumerate(lines, 1):
        line = _strip_comment(raw).rstrip()
        if not line.strip() or line.strip() in ("---", "..."):
            continue
        stripped = line.strip()
        if stripped.startswith("- ") or stripped == "-":
            if pending is None:
                raise ToolError(f"{path}:{number}: a list item outside a key")
            value, _ = keys[pending]
            if not isinstance(value, list):
                value = []
            value.append(_scalar(stripped[1:]))
            keys[pending] = (value, keys[pending][1])
            continue
        if line[0] in " \t":
            raise ToolError(f"{path}:{number}: nested YAML is not read in a map_server map")
        key, colon, value = line.partition(":")
        if not colon or not key.strip():
            raise ToolError(f"{path}:{number}: expected 'key: value', got '{raw.strip()}'")
        key, value = _scalar(key), value.strip()
        if value.startswith("["):
            if not value.endswith("]"):
                raise ToolError(f"{path}:{number}: key '{key}': unterminated list")
            inner = value[1:-1].strip()
            keys[key] = ([_scalar(v) for v in inner.split(",")] if inner else [], number)
        else:
            keys[key] = (_scalar(value), number)
        pending = key if value == "" else None
    return keys


def _number(path, keys, key, default=None):
    if key not in keys:
        if default is None:
            raise ToolError(f"{path}: no '{key}' key (a map_server YAML needs image, "
                            "resolution and origin)")
        return default
    value, line = keys[key]
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ToolError(f"{path}:{line}: '{key}' is not a number: {value!r}") from None
    if not math.isfinite(v):
        raise ToolError(f"{path}:{line}: '{key}' is not finite: {value!r}")
    return v


class Map:
    """An occupancy map: display grey levels (one byte a cell, image row 0 = top) + geometry."""

    def __init__(self, yaml_path):
        keys = read_map_yaml(yaml_path)
        if "image" not in keys or not isinstance(keys["image"][0], str) or not keys["image"][0]:
            raise ToolError(f"{yaml_path}: no 'image' key: not a map_server map YAML")
        self.resolution = _number(yaml_path, keys, "resolution")
        if self.resolution <= 0:
            raise ToolError(f"{yaml_path}:{keys['resolution'][1]}: 'resolution' must be > 0")
        if "origin" not in keys:
            raise ToolError(f"{yaml_path}: no 'origin' key (a map_server YAML needs image, "
                            "resolution and origin)")
        origin, line = keys["origin"]
        try:
            if not isinstance(origin, list) or len(origin) != 3:
                raise ValueError
            self.origin = [float(v) for v in origin]
            if not all(math.isfinite(v) for v in self.origin):
                raise ValueError
        except ValueError:
            raise ToolError(f"{yaml_path}:{line}: 'origin' must be a list [x, y, yaw] of "
                            f"numbers, got {origin!r}") from None
        negate = keys.get("negate", ("0", 0))
        if negate[0] not in ("0", "1", "true", "false"):
            raise ToolError(f"{yaml_path}:{negate[1]}: 'negate' must be 0 or 1, "
                            f"got {negate[0]!r}")
        self.negate = negate[0] in ("1", "true")
        occ = _number(yaml_path, keys, "occupied_thresh", 0.65)
        free = _number(yaml_path, keys, "free_thresh", 0.196)
        if not 0 <= free < occ <= 1:
            raise ToolError(f"{yaml_path}: thresholds must satisfy 0 <= free_thresh ({free:g}) "
                            f"< occupied_thresh ({occ:g}) <= 1")
        mode, mode_line = keys.get("mode", ("trinary", 0))
        if mode not in ("trinary", "scale"):
            raise ToolError(f"{yaml_path}:{mode_line}: mode {mode!r} is not drawn "
                            "(trinary or scale)")
        image = keys["image"][0]
        self.image_path = os.path.join(os.path.dirname(yaml_path), image)
        self.width, self.height, maxval, values = read_pgm(self.image_path, yaml_path)
        # Display grey for each grey level of the image, by map_server's rule.
        table = bytearray(maxval + 1)
        for v in range(maxval + 1):
            p = v / maxval if self.negate else (maxval - v) / maxval
            if p > occ:
                table[v] = OCCUPIED_GREY
            elif p < free:
                table[v] = FREE_GREY
            elif mode == "scale":
                ratio = (p - free) / (occ - free) if occ > free else 0.5
                table[v] = round(FREE_GREY + (OCCUPIED_GREY - FREE_GREY) * ratio)
            else:
                table[v] = UNKNOWN_GREY
        if maxval < 256:
            self.grey = bytes(values).translate(bytes(table) + bytes(256 - len(table)))
        else:
            self.grey = bytes(table[v] for v in values)

    def to_pixel(self, x, y, scale):
        """Continuous image coordinates (column, row from the top) of the world point (x, y)."""
        ox, oy, yaw = self.origin
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = x - ox, y - oy
        u, v = c * dx + s * dy, -s * dx + c * dy
        return u / self.resolution * scale, (self.height - v / self.resolution) * scale


def read_pgm(path, yaml_path):
    """(width, height, maxval, values) of a P5 or P2 PGM; values row-major, row 0 at the top."""
    where = f" (the image of {yaml_path})"
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise ToolError(f"{path}: cannot read{where}: {e.strerror}") from None
    pos = 0

    def token():
        nonlocal pos
        while pos < len(data):
            if data[pos:pos + 1].isspace():
                pos += 1
            elif data[pos:pos + 1] == b"#":
                while pos < len(data) and data[pos:pos + 1] != b"\n":
                    pos += 1
            else:
                break
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace() and data[pos:pos + 1] != b"#":
            pos += 1
        return data[start:pos]

    magic = token()
    if magic not in (b"P5", b"P2"):
        raise ToolError(f"{path}: not a PGM (P5 or P2){where}")
    try:
        width, height, maxval = int(token()), int(token()), int(token())
    except ValueError:
        raise ToolError(f"{path}: bad PGM header{where}") from None
    if width <= 0 or height <= 0 or not 0 < maxval < 65536:
        raise ToolError(f"{path}: bad PGM header: {width} x {height}, maxval {maxval}{where}")
    cells = width * height
    if magic == b"P5":
        pos += 1  # the single whitespace byte after maxval
        size = cells * (1 if maxval < 256 else 2)
        pixels = data[pos:pos + size]
        if len(pixels) < size:
            raise ToolError(f"{path}: {cells} pixels expected, the file ends after "
                            f"{len(pixels) // (1 if maxval < 256 else 2)}{where}")
        if maxval < 256:
            values = pixels
        else:
            values = struct.unpack(f">{cells}H", pixels)
    else:
        try:
            values = [int(t) for t in data[pos:].split()[:cells]]
        except ValueError:
            raise ToolError(f"{path}: a pixel is not a number{where}") from None
        if len(values) < cells:
            raise ToolError(f"{path}: {cells} pixels expected, {len(values)} present{where}")
    if max(values) > maxval:
        raise ToolError(f"{path}: a pixel is above maxval {maxval}{where}")
    return width, height, maxval, values


# ---------------------------------------------------------------------------------------------
# constraints


def read_constraints(path):
    """(edges, nodes): edges [(kind, a, b, active)], nodes {index: (x, y)}."""
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise ToolError(f"{path}: cannot read: {e.strerror}") from None
    except UnicodeDecodeError:
        raise ToolError(f"{path}: not a text file") from None
    edges, nodes, edge_lines = [], {}, []
    for number, raw in enumerate(lines, 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = line.split()
        where = f"{path}:{number}"
        try:
            if fields[0] == "edge":
                if len(fields) != 12:
                    raise ValueError(f"an edge line has 12 fields, this one {len(fields)}")
                kind = fields[1]
                if kind not in ("sequential", "loop"):
                    raise ValueError(f"edge kind '{kind}' (expected sequential or loop)")
                a, b = _index(fields[2], "A"), _index(fields[3], "B")
                for name, text in zip(("STAMP_A", "STAMP_B", "X", "Y", "THETA", "SIGMA_XY",
                                       "SIGMA_THETA"), fields[4:11]):
                    _finite(text, name)
                if fields[11] not in ("0", "1"):
                    raise ValueError(f"ACTIVE must be 0 or 1, got '{fields[11]}'")
                edges.append((kind, a, b, fields[11] == "1"))
                edge_lines.append(where)
            elif fields[0] == "node":
                if len(fields) != 6:
                    raise ValueError(f"a node line has 6 fields, this one {len(fields)}")
                i = _index(fields[1], "I")
                _finite(fields[2], "STAMP")
                x, y = _finite(fields[3], "X"), _finite(fields[4], "Y")
                _finite(fields[5], "THETA")
                if i in nodes:
                    raise ValueError(f"node {i} appears twice")
                nodes[i] = (x, y)
            else:
                raise ValueError(f"expected an 'edge' or 'node' line, got '{fields[0]}'")
        except ValueError as e:
            raise ToolError(f"{where}: {e}") from None
    for (kind, a, b, _), where in zip(edges, edge_lines):
        for n in (a, b):
            if n not in nodes:
                raise ToolError(f"{where}: {kind} edge {a}-{b}: node {n} has no 'node' line")
    return edges, nodes


def _index(text, name):
    try:
        v = int(text)
    except ValueError:
        raise ValueError(f"{name} is not a node index: '{text}'") from None
    if v < 0:
        raise ValueError(f"{name} is negative: {v}")
    return v


def _finite(text, name):
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"{name} is not a number: '{text}'") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} is not finite: '{text}'")
    return v


# ---------------------------------------------------------------------------------------------
# drawing


class Image:
    def __init__(self, width, height):
        self.width, self.height = width, height
        self.rgb = bytearray(width * height * 3)

    def set(self, x, y, colour):
        i = (y * self.width + x) * 3
        self.rgb[i:i + 3] = bytes(colour)

    def fill(self, x0, y0, x1, y1, colour):
        """Pixels [x0, x1) x [y0, y1), clipped to the image."""
        x0, x1 = max(0, x0), min(self.width, x1)
        row = bytes(colour) * max(0, x1 - x0)
        for y in range(max(0, y0), min(self.height, y1)):
            i = (y * self.width + x0) * 3
            self.rgb[i:i + len(row)] = row

    def line(self, x0, y0, x1, y1, colour):
        """A one-pixel line between continuous coordinates; False where it misses the image."""
        clipped = clip(x0, y0, x1, y1, self.width, self.height)
        if clipped is None:
            return False
        x0, y0, x1, y1 = clipped
        steps = max(1, int(math.ceil(max(abs(x1 - x0), abs(y1 - y0)))))
        c = bytes(colour)
        for k in range(steps + 1):
            t = k / steps
            x = min(self.width - 1, max(0, int(math.floor(x0 + (x1 - x0) * t))))
            y = min(self.height - 1, max(0, int(math.floor(y0 + (y1 - y0) * t))))
            i = (y * self.width + x) * 3
            self.rgb[i:i + 3] = c
        return True

    def png(self):
        raw = bytearray()
        stride = self.width * 3
        for y in range(self.height):
            raw.append(0)  # filter type 0 (none)
            raw += self.rgb[y * stride:(y + 1) * stride]

        def chunk(kind, body):
            return (struct.pack(">I", len(body)) + kind + body +
                    struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))

        ihdr = struct.pack(">IIBBBBB", self.width, self.height, 8, 2, 0, 0, 0)
        return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) +
                chunk(b"IDAT", zlib.compress(bytes(raw), 6)) + chunk(b"IEND", b""))


def clip(x0, y0, x1, y1, width, height):
    """The segment clipped to [0, width] x [0, height] (Liang-Barsky); None when outside."""
    t0, t1 = 0.0, 1.0
    dx, dy = x1 - x0, y1 - y0
    for p, q in ((-dx, x0), (dx, width - x0), (-dy, y0), (dy, height - y0)):
        if p == 0:
            if q < 0:
                return None
        else:
            r = q / p
            if p < 0:
                t0 = max(t0, r)
            else:
                t1 = min(t1, r)
            if t0 > t1:
                return None
    if (x0 + t0 * dx >= width and x0 + t1 * dx >= width) or \
            (y0 + t0 * dy >= height and y0 + t1 * dy >= height):
        return None  # only touches the far border, which lies just outside the last pixel
    return x0 + t0 * dx, y0 + t0 * dy, x0 + t1 * dx, y0 + t1 * dy


def render(the_map, edges, nodes, scale, legend):
    width, height = the_map.width * scale, the_map.height * scale
    if width * height > MAX_PIXELS:
        raise ToolError(f"--scale {scale} makes a {width} x {height} image: too large")
    image = Image(width, height)
    rgb = image.rgb
    for row in range(the_map.height):
        cells = the_map.grey[row * the_map.width:(row + 1) * the_map.width]
        line = bytearray(width)
        for k in range(scale):
            line[k::scale] = cells
        pixels = bytearray(width * 3)
        pixels[0::3] = pixels[1::3] = pixels[2::3] = line
        for k in range(scale):
            y = row * scale + k
            rgb[y * width * 3:(y + 1) * width * 3] = pixels
    outside = 0
    layers = ((("loop", True), GREEN), (("loop", False), RED), (("sequential", None), BLUE))
    for (kind, active), colour in layers:
        for e_kind, a, b, e_active in edges:
            if e_kind != kind or (active is not None and e_active != active):
                continue
            xa, ya = the_map.to_pixel(*nodes[a], scale)
            xb, yb = the_map.to_pixel(*nodes[b], scale)
            if not image.line(xa, ya, xb, yb, colour):
                outside += 1
    if legend and width >= LEGEND_MIN_SIZE[0] and height >= LEGEND_MIN_SIZE[1]:
        image.fill(0, 0, 3 * 12 + 2, 12, (255, 255, 255))
        for k, colour in enumerate((BLUE, GREEN, RED)):
            x = 2 + 12 * k
            image.fill(x, 2, x + 10, 10, (0, 0, 0))
            image.fill(x + 1, 3, x + 9, 9, colour)
    return image, outside


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="plot_constraints.py",
        description="Draw slam.pose_graph constraints over a map_server map, as a PNG: path "
                    "(sequential edges) blue, accepted loop closures green, rejected red.")
    parser.add_argument("map_yaml", metavar="MAP.yaml")
    parser.add_argument("constraints", metavar="CONSTRAINTS.txt")
    parser.add_argument("out", metavar="OUT.png")
    parser.add_argument("--scale", type=int, default=None,
                        help="pixels per map cell, each way (default 2 under 400 cells, else 1)")
    parser.add_argument("--no-legend", action="store_true",
                        help="no colour-swatch strip at the top-left")
    prog = "plot_constraints"

    def usage_error(message):  # one line, exit 2, as the tool's other errors
        usage = " ".join(parser.format_usage().split()[1:])
        print(f"{prog}: {message} (usage: {usage})", file=sys.stderr)
        sys.exit(2)

    parser.error = usage_error
    args = parser.parse_args(argv)
    try:
        if args.scale is not None and args.scale < 1:
            raise ToolError(f"--scale must be a positive integer, got {args.scale}")
        edges, nodes = read_constraints(args.constraints)
        the_map = Map(args.map_yaml)
        scale = args.scale
        if scale is None:
            scale = 2 if max(the_map.width, the_map.height) < 400 else 1
        image, outside = render(the_map, edges, nodes, scale, not args.no_legend)
        data = image.png()
        try:
            with open(args.out, "wb") as f:
                f.write(data)
        except OSError as e:
            raise ToolError(f"{args.out}: cannot write: {e.strerror}") from None
    except ToolError as e:
        print(f"{prog}: {e}", file=sys.stderr)
        return 2
    sequential = sum(1 for e in edges if e[0] == "sequential")
    accepted = sum(1 for e in edges if e[0] == "loop" and e[3])
    rejected = sum(1 for e in edges if e[0] == "loop" and not e[3])
    off = f", {outside} off the map" if outside else ""
    print(f"{prog}: {sequential} sequential, {accepted} accepted loop, {rejected} rejected loop "
          f"edges ({len(nodes)} nodes{off}) -> {args.out} ({image.width} x {image.height} px, "
          f"scale {scale})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
