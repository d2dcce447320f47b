// vdb_equal A.vdb B.vdb: exit 0 when the two files hold the same grids, voxel for voxel.
//
// Same grid names, each of the same type, class, transform, background and grid metadata, the
// same topology (active and inactive voxels and tiles) and the same values everywhere, inactive
// ones included. File-level metadata is not compared: every VDB file carries a random UUID.
// Exit 1 with the first difference on stderr, 2 on usage or an unreadable file.
#include <openvdb/openvdb.h>

#include <iostream>
#include <map>
#include <sstream>
#include <string>

namespace {

/// The first difference between two grids of type GridT, or "" when they are equal.
template <typename GridT>
std::string compareTyped(const openvdb::GridBase& baseA, const openvdb::GridBase& baseB) {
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

std::string compareGrids(const openvdb::GridBase& a, const openvdb::GridBase& b) {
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
    if (a.isType<openvdb::FloatGrid>()) return compareTyped<openvdb::FloatGrid>(a, b);
    if (a.isType<openvdb::Vec3SGrid>()) return compareTyped<openvdb::Vec3SGrid>(a, b);
    if (a.isType<openvdb::DoubleGrid>()) return compareTyped<openvdb::DoubleGrid>(a, b);
    if (a.isType<openvdb::Int32Grid>()) return compareTyped<openvdb::Int32Grid>(a, b);
    if (a.isType<openvdb::BoolGrid>()) return compareTyped<openvdb::BoolGrid>(a, b);
    return "grid type " + a.type() + " is not supported by vdb_equal";
}

std::map<std::string, openvdb::GridBase::Ptr> readGrids(const std::string& path) {
    openvdb::io::File file(path);
    file.open();
    std::map<std::string, openvdb::GridBase::Ptr> grids;
    const openvdb::GridPtrVecPtr all = file.getGrids();  // kept alive while iterating
    for (const openvdb::GridBase::Ptr& g : *all) grids[g->getName()] = g;
    return grids;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 3) {
        std::cerr << "usage: vdb_equal A.vdb B.vdb\n";
        return 2;
    }
    openvdb::initialize();
    std::map<std::string, openvdb::GridBase::Ptr> a, b;
    try {
        a = readGrids(argv[1]);
        b = readGrids(argv[2]);
    } catch (const std::exception& e) {
        std::cerr << "vdb_equal: " << e.what() << "\n";
        return 2;
    }
    const std::string where = std::string(argv[1]) + " vs " + argv[2] + ": ";
    for (const auto& [name, grid] : a)
        if (!b.count(name)) {
            std::cerr << where << "grid \"" << name << "\" only in the first\n";
            return 1;
        }
    for (const auto& [name, grid] : b) {
        if (!a.count(name)) {
            std::cerr << where << "grid \"" << name << "\" only in the second\n";
            return 1;
        }
        const std::string difference = compareGrids(*a.at(name), *grid);
        if (!difference.empty()) {
            std::cerr << where << "grid \"" << name << "\": " << difference << "\n";
            return 1;
        }
    }
    return 0;
}
