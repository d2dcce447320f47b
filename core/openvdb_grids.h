// OpenVDB's grids, for every file of blobflow that holds one: <openvdb/openvdb.h>, and the grid
// and tree classes of the grid types the stages and writers make (float, Vec3s, mask) declared as
// instantiated once, in openvdb_grids.cpp. Without the declarations each file that makes a grid
// instantiates and optimises the whole classes again (their virtual members among them), which
// was most of the compile time of the files that hold grids; their inline members are still
// inlined where they are called.
#pragma once

#include <openvdb/openvdb.h>

namespace openvdb {
OPENVDB_USE_VERSION_NAMESPACE
namespace OPENVDB_VERSION_NAME {

extern template class tree::Tree<FloatTree::RootNodeType>;
extern template class Grid<FloatTree>;
extern template class tree::Tree<Vec3STree::RootNodeType>;
extern template class Grid<Vec3STree>;
extern template class tree::Tree<MaskTree::RootNodeType>;
extern template class Grid<MaskTree>;

}  // namespace OPENVDB_VERSION_NAME
}  // namespace openvdb
