#!/usr/bin/env python3
"""The figures of the escape, measured, read from a cache folder of the default scene.

    tests/tools/escape_points.py BLOBFLOW DIR [--inert-seconds 2.5] [--star-frame N]

Runs `BLOBFLOW check DIR --json`: per frame, what the level-set stage measured on the posed
surfaces (`creature`: adhered tentacles, disc and column widths) and what the check measured on
the mesh (`anemone`: volume, ground gap, body axis, crown, flexions counted from the axis), and
reads one frame's mesh cache (binary PLY) for the star's skin. Prints each point with its
figure and PASS or FAIL; exit 0 when every point passes, 1 otherwise, 2 on bad arguments.
"""
import argparse
import json
import math
import struct
import subprocess
import sys


def ply_groups(path):
    """Vertices (x, y, z, nx, ny, nz, r, g, b, ...) and, per face, (vertex ids, group)."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    groups = [l.split()[2] for l in header if l.startswith("comment group ")]
    nv = nf = 0
    props = []
    face_group = False
    element = None
    for line in header:
        w = line.split()
        if w[:1] == ["element"]:
            element = w[1]
            if element == "vertex":
                nv = int(w[2])
            elif element == "face":
                nf = int(w[2])
        elif w[:1] == ["property"] and element == "vertex":
            props.append(w[2])
        elif w[:1] == ["property"] and element == "face" and w[-1] == "group":
            face_group = True
    stride = 4 * len(props)
    verts = [struct.unpack_from("<%df" % len(props), data, end + i * stride) for i in range(nv)]
    pos = end + nv * stride
    faces = []
    for _ in range(nf):
        n = data[pos]
        ids = struct.unpack_from("<%di" % n, data, pos + 1)
        pos += 1 + 4 * n
        g = 0
        if face_group:
            (g,) = struct.unpack_from("<i", data, pos)
            pos += 4
        faces.append((ids, g))
    return props, verts, faces, groups


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("blobflow")
    ap.add_argument("dir")
    ap.add_argument("--inert-seconds", type=float, default=2.5)
    ap.add_argument("--star-frame", type=int, default=None)
    a = ap.parse_args()
    out = subprocess.run([a.blobflow, "check", a.dir, "--json", "--quiet"], capture_output=True,
                         text=True)
    if out.returncode != 0:
        print(out.stderr, file=sys.stderr)
        return 1
    report = json.loads(out.stdout)
    frames = [f for f in report["frames"] if f.get("creature") and f.get("anemone")]
    if not frames:
        print("no creature states in", a.dir, file=sys.stderr)
        return 2
    c = [f["creature"] for f in frames]
    m = [f["anemone"] for f in frames]
    fps = 1.0 / (c[1]["time"] - c[0]["time"]) if len(c) > 1 else 24.0
    results = []

    rest = [s for s in c if s["phase"] == "rest"]
    speeds = [s["tentacle_tip_speed"] for s in rest]
    results.append(("1 tentacle tips move at rest (m/s, min over rest frames)",
                    min(speeds) if speeds else 0.0, bool(speeds) and min(speeds) > 0.0))

    before_response = [s for s in c if s["phase"] in ("rest", "latency")]
    adhered = max((s["tentacles_adhered"] for s in before_response), default=0)
    results.append(("2 tentacles adhered between contact and the initial response (max)",
                    adhered, adhered >= 4))

    ratio0 = c[0]["oral_disc_diameter"] / c[0]["column_radius"]
    elong = [s for s in c if s["phase"] == "elongation"]
    start = elong[0]["time"] if elong else 0.0
    opened = [s for s in elong if s["time"] >= start + 0.5]  # the disc reopens over 0.5 s
    worst = max((abs(s["oral_disc_diameter"] / s["column_radius"] / ratio0 - 1.0)
                 for s in opened), default=math.inf)
    results.append(("3 oral disc / column radius through elongation (worst relative change)",
                    worst, worst <= 0.10))

    flexions = report["flexions"] or 0
    results.append(("4 swimming flexions (counted from the measured body axis)", flexions,
                    flexions >= 6))

    inert = [(s, g) for s, g in zip(c, m) if s["activity"] == "inert"]
    seconds = len(inert) / fps
    # The measured axis's angle above the horizontal, the largest over the inert frames.
    lift = max((abs(90.0 - g["tilt_degrees"]) for _, g in inert), default=90.0)
    results.append(("5 inert stretch in seconds (set: %g s; the axis at most %.1f deg from "
                    "horizontal)" % (a.inert_seconds, lift), seconds,
                    bool(inert) and abs(seconds - a.inert_seconds) <= 1.5 / fps and lift <= 20))

    frame = a.star_frame or frames[0]["frame"]
    mesh = "%s/%s" % (a.dir, next(n for n in sorted(__import__("os").listdir(a.dir))
                                  if "_mesh.%04d." % frame in n))
    props, verts, faces, groups = ply_groups(mesh)
    star = groups.index("starfish") if "starfish" in groups else -1
    ny, red, green, blue = (props.index(k) for k in ("ny", "red", "green", "blue"))
    upper = set()
    for ids, g in faces:
        if g == star:
            upper.update(i for i in ids if verts[i][ny] > 0.7)
    lum = [0.2126 * verts[i][red] + 0.7152 * verts[i][green] + 0.0722 * verts[i][blue]
           for i in upper]
    spread = 0.0
    if len(lum) > 1:
        mean = sum(lum) / len(lum)
        spread = math.sqrt(sum((x - mean) ** 2 for x in lum) / len(lum))
    results.append(("6 star's upper-surface colour, frame %d (std dev of luminance over %d "
                    "vertices)" % (frame, len(lum)), spread, spread > 0.01))

    # The whole anemone's volume (closed meshes only) at the end of elongation against rest.
    rest_volume = next((g["volume"] for s, g in zip(c, m) if s["phase"] == "rest" and g["volume"]),
                       None)
    elongated = [g["volume"] for s, g in zip(c, m) if s["phase"] == "elongation" and g["volume"]]
    ratio = elongated[-1] / rest_volume if rest_volume and elongated else 0.0
    results.append(("7 anemone volume at full elongation / at rest (measured on the mesh)",
                    ratio, 1.05 <= ratio <= 1.5))

    # The jerk lifts it off the floor; re-attached at the end, it stands on it again.
    lifted = max((g["ground_gap"] for s, g in zip(c, m) if s["activity"] == "swimming"),
                 default=0.0)
    last_gap = m[-1]["ground_gap"]
    results.append(("8 ground gap swimming, most (m; %.4f m at the last frame)" % last_gap,
                    lifted, lifted >= 0.02 and abs(last_gap) <= 0.004))


    ok = True
    for name, value, passed in results:
        ok = ok and bool(passed)
        print("%-4s %s: %s" % ("PASS" if passed else "FAIL", name,
                               ("%.4g" % value) if isinstance(value, float) else value))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
