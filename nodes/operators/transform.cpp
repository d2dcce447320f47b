#include "nodes/operators/transform.h"

#include "core/value_error.h"
#include "nodes/core/material.h"
#include "nodes/core/node_registry.h"

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/matrix.hpp>

#include <cmath>
#include <limits>

namespace blobflow {

namespace {

Vec3 applyPoint(const glm::dmat4& m, const Vec3& p) { return Vec3(m * glm::dvec4(p, 1.0)); }

}  // namespace

Box3 transformBox(const glm::dmat4& m, const Box3& b) {
    if (b.empty()) return b;
    // The image of the centre, plus the half sizes through |m|: the corners' box, without
    // transforming eight corners (this runs for every leaf of every interval test).
    const Vec3 centre = applyPoint(m, b.center()), half = 0.5 * (b.hi - b.lo);
    const glm::dmat3 linear(m);
    Vec3 reach(0.0);
    for (int j = 0; j < 3; ++j) reach += glm::abs(linear[j]) * half[j];  // column j: axis j's image
    // A few units in the last place more, for the rounding of the centre and the half sizes.
    reach += 8.0 * std::numeric_limits<double>::epsilon() * (glm::abs(centre) + reach);
    return {centre - reach, centre + reach};
}

AffineTransform::AffineTransform(NodePtr child, const glm::dmat4& worldFromLocal)
    : mChild(std::move(child)), mWorldFromLocal(worldFromLocal) {
    const double det = glm::determinant(glm::dmat3(worldFromLocal));
    if (!std::isfinite(det) || std::abs(det) < 1e-12)
        throw ValueError("transform matrix is not invertible (a scale of 0?)");
    mLocalFromWorld = glm::inverse(worldFromLocal);
    if (mChild) mUniform = mChild->uniformMaterial();
}

glm::dmat4 AffineTransform::compose(const Vec3& translate, const Vec3& rotateAxis,
                                    double angleDegrees, const Vec3& scale) {
    glm::dmat4 m = glm::translate(glm::dmat4(1.0), translate);
    if (angleDegrees != 0.0) {
        const double len = glm::length(rotateAxis);
        if (len <= 0.0) throw ValueError("rotation axis must not be the zero vector");
        m = glm::rotate(m, glm::radians(angleDegrees), rotateAxis / len);
    }
    return glm::scale(m, scale);
}

double AffineTransform::value(const Vec3& p) const {
    return mChild->value(applyPoint(mLocalFromWorld, p));
}

double AffineTransform::boundedValue(const Vec3& p) const {
    return mChild->boundedValue(applyPoint(mLocalFromWorld, p));
}

Vec3 AffineTransform::gradient(const Vec3& p) const {
    // Chain rule: grad_world = (M^-1)^T grad_local.
    const Vec3 g = mChild->gradient(applyPoint(mLocalFromWorld, p));
    return glm::transpose(glm::dmat3(mLocalFromWorld)) * g;
}

Material AffineTransform::material(const Vec3& p) const {
    if (mUniform) return *mUniform;
    return mChild->material(applyPoint(mLocalFromWorld, p));
}

double AffineTransform::valueAndMaterial(const Vec3& p, Material& m) const {
    if (mUniform) return Node::valueAndMaterial(p, m);  // nothing below varies
    return mChild->valueAndMaterial(applyPoint(mLocalFromWorld, p), m);
}

std::optional<Vec2> AffineTransform::uv(const Vec3& p) const {
    return mChild->uv(applyPoint(mLocalFromWorld, p));
}

Vec3 AffineTransform::forward(const Vec3& q) const { return applyPoint(mWorldFromLocal, q); }

Box3 AffineTransform::bounds() const { return transformBox(mWorldFromLocal, mChild->bounds()); }

Interval AffineTransform::interval(const Box3& b) const {
    // The local box around the image of b contains it, so the child's range there is wider.
    return mChild->interval(transformBox(mLocalFromWorld, b));
}

void registerTransformNodes(NodeRegistry& registry) {
    NodeType t =
        nodeType(NodeKind::Transform,
                 "affine transform of its child: matrix * translate * rotate * scale", 1, 1);
    const auto translate =
        t.add<Vec3>(param::vec3("translate", false, Vec3(0.0), "m", "translation"));
    const auto axis = t.add<Vec3>(param::vec3("rotate_axis", false, Vec3(0.0, 1.0, 0.0), "",
                                              "rotation axis (any length > 0)"));
    const auto degrees = t.add<double>(param::scalar(
        "rotate_degrees", 0.0, {}, "deg", "rotation angle about rotate_axis, right-handed"));
    const auto scale = t.add<Vec3>(
        param::vec3("scale", false, Vec3(1.0), "", "scale factors along x, y, z (non-zero)"));
    const auto matrix =
        t.add<Mat4>(param::matrix("matrix",
                                  "any invertible affine matrix, applied after the "
                                  "others (a matrix track: follow_path, compose, ...)"));
    t.build = [=](const ParamValues& v, std::vector<NodePtr> c) -> NodePtr {
        return std::make_shared<AffineTransform>(
            c[0],
            v[matrix] * AffineTransform::compose(v[translate], v[axis], v[degrees], v[scale]));
    };
    registry.add(std::move(t));
}

}  // namespace blobflow
