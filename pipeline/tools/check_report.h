// The check stage's rules and reports, made of its values (pipeline/stages/check.h): the rules a
// CI job gates on, the JSON report, the table for terminals and the SVG plot.
#pragma once

#include "pipeline/stages/check.h"

#include <nlohmann/json_fwd.hpp>

#include <optional>
#include <string>
#include <vector>

namespace blobflow {

/// An inclusive integer range; either side may be unset.
struct CountRange {
    std::optional<long long> min;
    std::optional<long long> max;
    bool contains(long long v) const { return (!min || v >= *min) && (!max || v <= *max); }
};

/// Expectations a CI job gates on. Unset members are not checked.
struct CheckRules {
    std::optional<bool> nonempty;  ///< every frame has a surface
    std::optional<bool> closed;
    std::optional<bool> manifold;
    std::optional<double> volumeMin;       ///< m^3, mesh volume of every frame
    std::optional<double> volumeMax;       ///< m^3
    std::optional<CountRange> components;  ///< connected components of every frame
    std::optional<CountRange> genus;       ///< meshGenus of every frame (a null genus fails)
    /// Largest allowed volumeChanges() entry, a fraction (0.1: 10 %) >= 0.
    std::optional<double> maxVolumeChange;
    /// Largest allowed AdvectionResidual::advectedVoxels of a frame with a next frame (voxels);
    /// a frame without velocities fails.
    std::optional<double> maxVelocityResidual;

    bool any() const {
        return nonempty || closed || manifold || volumeMin || volumeMax || components || genus ||
               maxVolumeChange || maxVelocityResidual;
    }
};

/// Parses rules written as a comma-separated list, e.g.
/// "nonempty,closed,manifold,volume=0.1:0.5,components=1:3,genus=0,max_volume_change=0.05":
/// volume=MIN:MAX (m^3), components=N or MIN:MAX and genus=N or MIN:MAX (integers >= 0; either
/// side of MIN:MAX may be empty), max_volume_change=FRACTION (a number >= 0), velocities (the
/// velocity residual at most kVelocityResidualVoxels) or velocities=VOXELS.
/// @throw std::invalid_argument naming the rule it cannot read.
CheckRules parseCheckRules(const std::string& text);

/// Human-readable failures of the rules over the frames; empty when every rule holds.
std::vector<std::string> evaluateRules(const CheckRules& rules,
                                       const std::vector<FrameCheck>& frames);

/// The bound of the rule `velocities`: advected vertices within half a voxel of the next frame's
/// surface, on average (a mesh left where it is reads its whole motion there).
constexpr double kVelocityResidualVoxels = 0.5;

/// Version of the JSON report's schema (docs/check-schema.md); raised whenever a field changes.
constexpr int kCheckSchemaVersion = 7;

/// JSON report: {"schema": "blobflow.check", "version": kCheckSchemaVersion, "frames": [...],
/// "failures": [...], "passed": bool, "missing_frames": [...]}; every field is documented in
/// docs/check-schema.md. `missing`: the frames left out with --allow-missing.
nlohmann::json checkReportJson(const std::vector<FrameCheck>& frames,
                               const std::vector<std::string>& failures,
                               const std::vector<int>& missing = {});

/// Fixed-width table, one line per frame, for terminals. Creature columns (phase, tentacles,
/// pedal disc, body axis, tip speed, adhered, oral disc, column, activity) are added when some
/// frame has a creature state, and the anemone's measured ones (volume, ground gap, crown,
/// tilt, flexions) when some frame's mesh has it.
std::string checkReportTable(const std::vector<FrameCheck>& frames);

/// Draws the report as an SVG (writeSvgPlots): mesh and level-set volume per frame, and
/// components and genus per frame, two charts stacked. @throw IoError on failure.
void writeCheckPlot(const std::string& path, const std::vector<FrameCheck>& frames);

}  // namespace blobflow
