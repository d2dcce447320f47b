"""Reads every .vdb of a cache folder with OpenVDB's Python binding (Debian's python3-openvdb):
each file's grids listed without their trees (readAllGridMetadata), then each grid read by name
(read), checked against the kinds blobflow writes. Exit 0 when all read; 1 with the reason."""
import glob
import os
import sys

import pyopenvdb

# grid name -> (Python grid type, grid class) of what blobflow writes
EXPECTED = {
    "surface": ("FloatGrid", "level set"),
    "density": ("FloatGrid", "fog volume"),
    "Cd": ("Vec3SGrid", None),
    "uv": ("Vec3SGrid", None),
    "roughness": ("FloatGrid", None),
    "creature": ("FloatGrid", None),
    "vel": ("Vec3SGrid", None),
    "rest": ("Vec3SGrid", None),
}


def main(folder, required):
    paths = sorted(glob.glob(os.path.join(folder, "*.vdb")))
    if not paths:
        sys.exit(f"{folder}: no .vdb files")
    seen = set()
    for path in paths:
        metas = pyopenvdb.readAllGridMetadata(path)
        names = [m.name for m in metas]
        if "surface" not in names:
            sys.exit(f"{path}: grids {names}, without the level set 'surface'")
        for meta in metas:
            if meta.name not in EXPECTED:
                sys.exit(f"{path}: unexpected grid {meta.name!r}")
            grid = pyopenvdb.read(path, meta.name)
            kind, grid_class = EXPECTED[meta.name]
            if type(grid).__name__ != kind:
                sys.exit(f"{path}: grid {meta.name!r} is a {type(grid).__name__}, not a {kind}")
            if grid_class and grid.gridClass.lower().replace("_", " ") != grid_class:
                sys.exit(f"{path}: grid {meta.name!r} has class {grid.gridClass!r}")
            if grid.activeVoxelCount() == 0:
                sys.exit(f"{path}: grid {meta.name!r} has no active voxels")
            if meta.name == "vel":  # what renderers need to blur from it
                if grid.vectorType != "contravariant relative" or grid["units"] != "m/s":
                    sys.exit(f"{path}: grid 'vel' is {grid.vectorType!r} in {grid['units']!r}, "
                             "not contravariant relative in m/s")
                if not grid["frame_rate"] > 0:
                    sys.exit(f"{path}: grid 'vel' has no frame_rate")
            seen.add(meta.name)
        if "blobflow:frame" not in metas[names.index("surface")]:
            sys.exit(f"{path}: the level set has no blobflow:frame metadata")
    missing = set(required) - seen
    if missing:
        sys.exit(f"{folder}: no file held the grids {sorted(missing)}")
    print(f"{len(paths)} files read, grids {sorted(seen)}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
