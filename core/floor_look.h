// The sea floor as the exporters write it: a static part beside the frames' meshes.
#pragma once

#include <glm/vec3.hpp>

#include <string>

namespace blobflow {

/// A horizontal rectangle, y = height over [x0, x1] x [z0, z1], facing +Y, with one colour and
/// roughness: a glTF node and a USD Mesh of its own, not animated. Not in the level set: a plane
/// has no inside to sample, and it would join the creatures' surfaces where they rest on it.
struct FloorLook {
    std::string part = "floor";
    double height = 0.0;
    double x0 = -0.5, z0 = -0.5, x1 = 0.5, z1 = 0.5;
    glm::vec3 color{0.8f, 0.8f, 0.8f};  ///< linear RGB in [0, 1]
    double roughness = 0.5;             ///< in [0, 1]

    /// Its corners, counter-clockwise seen from above (+Y).
    glm::vec3 corner(int i) const {
        const double x[] = {x0, x0, x1, x1}, z[] = {z0, z1, z1, z0};
        return {float(x[i]), float(height), float(z[i])};
    }
};

}  // namespace blobflow
