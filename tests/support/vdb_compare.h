// Two .vdb files compared grid by grid: what "the same level sets" means in the tests, since
// every file OpenVDB writes carries a random UUID (its bytes differ from run to run).
#pragma once

#include <openvdb/openvdb.h>

#include <map>
#include <sstream>
#include <string>

namespace blobflow::test {

namespace detail {

/// The first difference between two grids of type GridT, or "" when they are equal.
template <typename GridT>
std::string gridValueDifference(const openvdb::GridBase& baseA, const openvdb::GridBase& baseB) {
    const auto& a = static_cast<const GridT&>(baseA);
    const auto& b = static_cast<const GridT&>(baseB);
    if (a.background() != b.background()) return "backgrounds differ";
    if (a.activeVoxelCount() != b.activeVoxelCount())
        return "active voxels " + std::to_string(a.activeVoxelCount()) + " vs " +
               std::to_string(b.activeVoxelCount());
    if (!a.tree().hasSameTopology(b.tree())) return "topologies differ";
    const auto acc = b.getConstAccessor();
    for (auto it = a.cbeginValueAll(); it; ++it) {
        const openvdb::Coord c = it.getCoord();
        if (!(*it == acc.getValue(c)) || it.isValueOn() != acc.isValueOn(c)) {
            std::ostringstream s;
            s << "values differ at " << c << ": " << *it << " vs " << acc.getValue(c);
            return s.str();
        }
    }
    return "";
}

}  // namespace detail

/// The first difference between two grids (type, class, transform, every grid metadata item,
/// background, topology, every value, inactive ones included), or "" when they are equal.
inline std::string gridDifference(const openvdb::GridBase& a, const openvdb::GridBase& b) {
    if (a.type() != b.type()) return "types " + a.type() + " vs " + b.type();
    if (a.getGridClass() != b.getGridClass()) return "grid classes differ";
    if (a.transform() != b.transform()) return "transforms differ";
    if (a.metaCount() != b.metaCount()) return "grid metadata counts differ";
    for (auto m = a.beginMeta(); m != a.endMeta(); ++m) {
        const openvdb::Metadata::ConstPtr other = b[m->first];
        if (!other || *other != *m->second)
            return "metadata \"" + m->first + "\": " + m->second->str() + " vs " +
                   (other ? other->str() : std::string("(none)"));
    }
    if (a.isType<openvdb::FloatGrid>())
        return detail::gridValueDifference<openvdb::FloatGrid>(a, b);
    if (a.isType<openvdb::Vec3SGrid>())
        return detail::gridValueDifference<openvdb::Vec3SGrid>(a, b);
    if (a.isType<openvdb::DoubleGrid>())
        return detail::gridValueDifference<openvdb::DoubleGrid>(a, b);
    if (a.isType<openvdb::Int32Grid>())
        return detail::gridValueDifference<openvdb::Int32Grid>(a, b);
    if (a.isType<openvdb::BoolGrid>()) return detail::gridValueDifference<openvdb::BoolGrid>(a, b);
    return "grid type " + a.type() + " is not compared";
}

/// The first difference between the grids of two .vdb files (the same names, each grid as
/// gridDifference compares them), or "" when they hold the same grids. File-level metadata is
/// not compared (the random UUID). Call openvdb::initialize() first.
inline std::string vdbDifference(const std::string& pathA, const std::string& pathB) {
    const auto readGrids = [](const std::string& path) {
        openvdb::io::File file(path);
        file.open();
        std::map<std::string, openvdb::GridBase::Ptr> grids;
        const openvdb::GridPtrVecPtr all = file.getGrids();  // kept alive while iterated
        for (const openvdb::GridBase::Ptr& g : *all) grids[g->getName()] = g;
        return grids;
    };
    const auto a = readGrids(pathA), b = readGrids(pathB);
    for (const auto& [name, grid] : a)
        if (!b.count(name)) return "grid \"" + name + "\" only in " + pathA;
    for (const auto& [name, grid] : b) {
        if (!a.count(name)) return "grid \"" + name + "\" only in " + pathB;
        const std::string difference = gridDifference(*a.at(name), *grid);
        if (!difference.empty()) return "grid \"" + name + "\": " + difference;
    }
    return "";
}

}  // namespace blobflow::test
