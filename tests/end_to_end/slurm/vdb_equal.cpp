// vdb_equal A.vdb B.vdb: exit 0 when the two files hold the same grids, voxel for voxel, as
// the tests compare them (tests/support/vdb_compare.h: names, types, classes, transforms, grid
// metadata, topology and every value; not the file-level metadata, whose UUID is random).
// Exit 1 with the first difference on stderr, 2 on usage or an unreadable file.
#include "tests/support/vdb_compare.h"

#include <iostream>
#include <string>

int main(int argc, char** argv) {
    if (argc != 3) {
        std::cerr << "usage: vdb_equal A.vdb B.vdb\n";
        return 2;
    }
    openvdb::initialize();
    std::string difference;
    try {
        difference = blobflow::test::vdbDifference(argv[1], argv[2]);
    } catch (const std::exception& e) {
        std::cerr << "vdb_equal: " << e.what() << "\n";
        return 2;
    }
    if (difference.empty()) return 0;
    std::cerr << argv[1] << " vs " << argv[2] << ": " << difference << "\n";
    return 1;
}
