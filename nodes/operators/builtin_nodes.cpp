#include "nodes/operators/builtin_nodes.h"

#include "nodes/fields/primitives.h"
#include "nodes/operators/blends.h"
#include "nodes/operators/bumps.h"
#include "nodes/operators/contact.h"
#include "nodes/operators/operators.h"
#include "nodes/operators/refinement.h"
#include "nodes/operators/transform.h"
#include "nodes/operators/warps.h"

namespace blobflow {

void registerBuiltinNodes(NodeRegistry& registry) {
    registerPrimitiveNodes(registry);
    registerOperatorNodes(registry);
    registerTransformNodes(registry);
    registerWarpNodes(registry);
    registerBlendNodes(registry);
    registerRefinementNodes(registry);
    registerContactNodes(registry);
    registerBumpNodes(registry);
}

const NodeRegistry& builtinNodeRegistry() {
    static const NodeRegistry registry = [] {
        NodeRegistry r;
        registerBuiltinNodes(r);
        return r;
    }();
    return registry;
}

}  // namespace blobflow
