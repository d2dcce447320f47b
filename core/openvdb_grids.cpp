// The one instantiation of the grid and tree classes openvdb_grids.h declares. libopenvdb holds
// only the members it uses itself, so every member is instantiated here.
#include "core/openvdb_grids.h"

namespace openvdb {
OPENVDB_USE_VERSION_NAMESPACE
namespace OPENVDB_VERSION_NAME {

template class tree::Tree<FloatTree::RootNodeType>;
template class Grid<FloatTree>;
template class tree::Tree<Vec3STree::RootNodeType>;
template class Grid<Vec3STree>;
template class tree::Tree<MaskTree::RootNodeType>;
template class Grid<MaskTree>;

}  // namespace OPENVDB_VERSION_NAME
}  // namespace openvdb
