// How a part of a scene lets light through: what glTF's KHR_materials_transmission, _volume and
// _ior and UsdPreviewSurface's opacity and ior carry to renderers.
#pragma once

#include <glm/vec3.hpp>

#include <string>

namespace blobflow {

/// A part's translucency. The default is opaque.
struct Translucency {
    double transmission = 0.0;  ///< in [0, 1]: the share of light that passes through (0 opaque)
    double thickness = 0.0;     ///< metres, >= 0: how thick the part is where light crosses it
    /// Linear RGB in [0, 1]: the colour white light takes after attenuationDistance inside.
    glm::vec3 attenuationColor{1.0f, 1.0f, 1.0f};
    double attenuationDistance = 0.0;  ///< metres, >= 0; 0: light is not attenuated inside
    double ior = 1.5;                  ///< index of refraction, in [1, 3]

    bool translucent() const { return transmission > 0.0; }
};

/// One part of a scene's meshes (a face group: a creature, or the tree) and how it looks beyond
/// its vertex colours and roughness.
struct PartLook {
    std::string part;
    Translucency translucency;
};

}  // namespace blobflow
