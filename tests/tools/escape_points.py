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
import os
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

    # The crown opens: at the end of elongation the oral disc is wider than at rest while the
    # column is thinner, and the tentacles reach farther from the axis than at rest.
    elong = [(s, g) for s, g in zip(c, m) if s["phase"] == "elongation"]
    disc = col = crown = 0.0
    if elong:
        s, g = elong[-1]
        disc = s["oral_disc_diameter"] / c[0]["oral_disc_diameter"]
        col = s["column_radius"] / c[0]["column_radius"]
        crown = g["crown_width"] / m[0]["crown_width"] if m[0]["crown_width"] else 0.0
    results.append(("3 oral disc at the end of elongation / at rest (column radius x%.3f, crown "
                    "width x%.3f)" % (col, crown), disc, disc >= 1.1 and col < 1.0 and crown > 1.0))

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

    # A hydrostatic body: the anemone's volume (closed meshes only) changes by the water it takes
    # in alone. Within 3 % of rest before the response and after recovery; about 7/6 of it (5 %)
    # at full elongation, and within 3 % of that through detachment, swimming, the fall and lying.
    vol = [(s, g["volume"]) for s, g in zip(c, m) if g["volume"]]
    rest_volume = next((v for s, v in vol if s["phase"] == "rest"), None)
    elongated = [v for s, v in vol if s["phase"] == "elongation"]
    full = elongated[-1] if elongated else None
    gain = full / rest_volume if rest_volume and full else 0.0
    # At rest, and re-attaching with the water let out: the rest volume; detached until it lies
    # inert (letting the water out): the full one.
    calm = [v / rest_volume for s, v in vol if s["phase"] in ("rest", "latency")
            or (s["phase"] == "recovery" and s["activity"] == "attached")] if rest_volume else []
    moving = [v / full for s, v in vol
              if s["phase"] in ("detachment", "swimming")
              or (s["phase"] == "recovery" and s["activity"] == "swimming")] if full else []
    calm_off = max((abs(x - 1.0) for x in calm), default=math.inf)
    moving_off = max((abs(x - 1.0) for x in moving), default=math.inf)
    results.append(("7 anemone volume at full elongation / at rest (measured on the mesh; at "
                    "rest within %.1f %%, detached within %.1f %% of full elongation)"
                    % (100 * calm_off, 100 * moving_off), gain,
                    abs(gain - 7.0 / 6.0) <= 0.05 * 7.0 / 6.0 and calm_off <= 0.03
                    and moving_off <= 0.03))

    # The jerk lifts it off the floor; re-attached at the end, it stands on it again.
    lifted = max((g["ground_gap"] for s, g in zip(c, m) if s["activity"] == "swimming"),
                 default=0.0)
    last_gap = m[-1]["ground_gap"]
    results.append(("8 ground gap swimming, most (m; %.4f m at the last frame)" % last_gap,
                    lifted, lifted >= 0.02 and abs(last_gap) <= 0.004))

    # The floor (the manifest's, y = 0 by default): neither creature below it by more than a
    # voxel in any frame; lying inert, the anemone on it (within 1.5 voxels); at the last frame,
    # its pedal disc flat on it: within a voxel, the axis upright.
    with open(os.path.join(a.dir, "blobflow.json")) as f:
        manifest = json.load(f)
    floor = (manifest.get("floor") or {}).get("height", 0.0)
    voxel = manifest["voxel_size"]
    deepest = min(g["ground_gap"] - floor for g in m)
    star = [g["star_ground_gap"] - floor for g in m if g.get("star_ground_gap") is not None]
    star_deepest = min(star, default=-math.inf)
    inert_gap = max((g["ground_gap"] - floor for _, g in inert), default=math.inf)
    end_gap, end_tilt = m[-1]["ground_gap"] - floor, m[-1]["tilt_degrees"]
    results.append(("10 the floor: the anemone's deepest below it (m; the star's %.4f, lying "
                    "inert at most %.4f above, at the end %.4f at %.1f deg)"
                    % (star_deepest, inert_gap, end_gap, end_tilt), deepest,
                    deepest >= -voxel and star_deepest >= -voxel and inert_gap <= 1.5 * voxel
                    and abs(end_gap) <= voxel and end_tilt <= 5.0))

    # Abrupt bends, from the measured axis over the swimming frames: at each tilt peak (10 deg or
    # more), the rise from upright (below 5 deg) and the return to it, the interval to the next
    # peak, and the bending plane's azimuth (folded to a half turn: the sides alternate).
    swim = [g for s, g in zip(c, m) if s["phase"] == "swimming"]
    tilt = [g["tilt_degrees"] for g in swim]
    peaks = [i for i in range(1, len(tilt) - 1)
             if tilt[i] >= 10.0 and tilt[i] >= tilt[i - 1] and tilt[i] > tilt[i + 1]]

    def frames_to_upright(i, step):
        n = 0
        while 0 <= i + step < len(tilt) and tilt[i] >= 5.0:
            i += step
            n += 1
        return n

    def median(v):
        v = sorted(v)
        return 0.5 * (v[(len(v) - 1) // 2] + v[len(v) // 2]) if v else 0.0

    rise = median([frames_to_upright(i, -1) / fps for i in peaks])
    back = median([frames_to_upright(i, 1) / fps for i in peaks])
    gaps = [(b - a) / fps for a, b in zip(peaks, peaks[1:])]
    mean = sum(gaps) / len(gaps) if gaps else 0.0
    cv = math.sqrt(sum((x - mean) ** 2 for x in gaps) / len(gaps)) / mean if mean else 0.0
    az = [(math.degrees(math.atan2(swim[i]["body_axis"][2], swim[i]["body_axis"][0])) + 90.0)
          % 180.0 - 90.0 for i in peaks]
    spread = max(az) - min(az) if az else 0.0
    results.append(("9 flexions' median rise / median return in s (%.3g / %.3g; interval CV "
                    "%.2f, bending planes over %.0f deg)" % (rise, back, cv, spread), len(peaks),
                    len(peaks) >= 6 and rise < back and cv > 0.1 and spread > 10.0))

    ok = True
    for name, value, passed in results:
        ok = ok and bool(passed)
        print("%-4s %s: %s" % ("PASS" if passed else "FAIL", name,
                               ("%.4g" % value) if isinstance(value, float) else value))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
