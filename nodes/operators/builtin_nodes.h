// The registry of every built-in node type: the fields' primitives and the operators. It sits at
// the top of the operators layer because it is the one place that sees every family; each
// family's register function is declared in its own header, beside its nodes.
#pragma once

#include "nodes/core/node_registry.h"

namespace blobflow {

/// Adds every built-in family (primitives, operators, transforms, warps, blends, refinement,
/// contact, bumps).
void registerBuiltinNodes(NodeRegistry& registry);

/// A registry holding the built-in node types.
const NodeRegistry& builtinNodeRegistry();

}  // namespace blobflow
