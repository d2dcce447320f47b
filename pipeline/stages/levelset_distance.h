// Level-set stage, distance step: sampled field values T - f to a narrow band of distances.
#pragma once

#include "core/openvdb_grids.h"

#include <openvdb/util/NullInterrupter.h>

#include <cstddef>

namespace blobflow {

/// Turns `approx` in place into a narrow-band level set and returns it, or returns nullptr when
/// no face-neighbouring voxels have opposite signs (nothing crosses the threshold).
///
/// `approx` holds T - f (negative inside) at the voxels of its leaves, every voxel of a leaf
/// active, with inactive tiles of +-background elsewhere, of the right sign (and background as
/// the tree's background: signedFloodFillWithValues), which it keeps. Only the signs are
/// read, except at the crossing voxels (a face neighbour has the other sign) and at those
/// opposite neighbours, whose values must be the field's.
///
/// 1. Each crossing voxel gets the point nearest it on the plane through the crossings on its
///    axes, linearly interpolated (the estimate of OpenVDB's FastSweeping::initSdf).
/// 2. A layer at a time (`halfWidthVoxels` layers, 26-neighbourhood), each voxel next to the band
/// takes, of its band neighbours' surface points, the
///    one nearest it, moved along the chord to the second nearest when that is a neighbouring
///    point (the points are a voxel apart): its distance is the distance to that point.
///    OpenVDB's initSdf and LevelSetTracker layers did the same in about 3 times the time.
/// 3. Voxels at `background` (metres) or farther become inactive with value +-background.
///
/// The result depends only on those values, not on the thread count. `peakBytes`, if given, is
/// raised to the bytes this step holds at its widest (the grid and its masks).
/// `interrupter`, if given, is polled between the steps and layers: FrameInterrupted
/// (pipeline/run/interrupt.h) when it says stop.
openvdb::FloatGrid::Ptr distancesFromSamples(openvdb::FloatGrid::Ptr approx, float background,
                                             int halfWidthVoxels, size_t* peakBytes,
                                             openvdb::util::NullInterrupter* interrupter = nullptr);

}  // namespace blobflow
