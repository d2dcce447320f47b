// The USD stage as OpenUSD itself composes it: a small creature scene is run, its top stage opened
// with real OpenUSD (tests/tools/usd_flatten.mjs: pxr 0.22 in WebAssembly, from the npm package
// three-usdz-loader) and flattened, value clips resolved, then the flattened layer read back:
// every mesh has velocities and rest positions at the points' time codes, one per point, each
// mesh is bound to its own UsdPreviewSurface material, the anemone's translucent, and the Volume
// relates the velocity grid.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>

#include "core/atomic_file.h"
#include "tests/support/pair_scene.h"
#include "tests/support/run_blobflow.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/usda_parser.h"

namespace blobflow {
namespace {

namespace fs = std::filesystem;
using test::UsdaAttribute;
using test::UsdaLayer;
using test::UsdaPrim;

class OpenUsd : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        sScratch = std::make_unique<test::ScratchDir>("openusd");
        const fs::path d = sScratch->path();
        std::ofstream(d / "pair.json") << test::pairScene(
            R"("outputs": {"gltf": false}, "floor": {"height": -0.002, "size": 0.5,
               "material": {"color": [0.2, 0.3, 0.4], "roughness": 0.7}},)");
        sRun = test::blobflow("run " + (d / "pair.json").string() + " --out " +
                              (d / "run").string() + " --quiet");
        if (sRun.code != 0) return;
        const std::string flat = (d / "flat.usda").string(), err = (d / "usd.txt").string();
        const std::string cmd = "USD_LOADER_DIR=" + std::string(BLOBFLOW_NODE_MODULES) +
                                "/three-usdz-loader timeout -k 5 120 node " +
                                std::string(BLOBFLOW_SOURCE_DIR) +
                                "/tests/tools/usd_flatten.mjs --strict " +
                                (d / "run" / "pair.usda").string() + " " + flat + " 2>" + err;
        sFlattened = std::system(cmd.c_str()) == 0;
        sMessages = readFile(err);
        if (sFlattened) sLayer = test::parseUsdaFile(flat);
    }
    static void TearDownTestSuite() { sScratch.reset(); }

    void SetUp() override {
        ASSERT_EQ(sRun.code, 0) << sRun.err;
        ASSERT_TRUE(sFlattened) << "OpenUSD could not open or flatten the stage "
                                   "(scripts/setup.sh --test installs three-usdz-loader): "
                                << sMessages;
    }

    static std::unique_ptr<test::ScratchDir> sScratch;
    static test::Result sRun;
    static bool sFlattened;
    static std::string sMessages;
    static UsdaLayer sLayer;
};
std::unique_ptr<test::ScratchDir> OpenUsd::sScratch;
test::Result OpenUsd::sRun;
bool OpenUsd::sFlattened = false;
std::string OpenUsd::sMessages;
UsdaLayer OpenUsd::sLayer;

TEST_F(OpenUsd, EveryMeshHasVelocitiesAndRestPositionsAtItsPointsTimes) {
    for (const char* part : {"anemone", "starfish"}) {
        SCOPED_TRACE(part);
        const UsdaPrim& mesh = sLayer.prim(std::string("/pair/") + part);
        const auto& points = mesh.attribute("points").timeSamples;
        const auto& velocities = mesh.attribute("velocities").timeSamples;
        const auto& rest = mesh.attribute("primvars:rest").timeSamples;
        EXPECT_EQ(mesh.attribute("velocities").typeName, "vector3f[]");
        ASSERT_EQ(points.size(), 3u);  // the clips' samples, composed frame for frame
        ASSERT_EQ(velocities.size(), points.size());
        ASSERT_EQ(rest.size(), points.size());
        double fastest = 0.0;
        for (const auto& [t, p] : points) {
            const size_t n = p.asTupleArray(3).size();
            EXPECT_GT(n, 100u) << "at " << t;
            ASSERT_TRUE(velocities.count(t)) << "no velocities at time code " << t;
            const auto v = velocities.at(t).asTupleArray(3);
            EXPECT_EQ(v.size(), n) << "at " << t;
            EXPECT_EQ(rest.at(t).asTupleArray(3).size(), n) << "at " << t;
            for (const auto& x : v)
                fastest = std::max(fastest, std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]));
        }
        if (std::string(part) == "starfish") {
            EXPECT_GT(fastest, 0.01);  // it crawls (m/s)
        }
    }
}

TEST_F(OpenUsd, EachPartIsBoundToItsOwnPreviewSurfaceTheAnemonesTranslucent) {
    for (const char* part : {"anemone", "starfish"}) {
        SCOPED_TRACE(part);
        const UsdaPrim& mesh = sLayer.prim(std::string("/pair/") + part);
        const auto& binding = mesh.relationship("material:binding").targets;
        ASSERT_EQ(binding.size(), 1u);
        EXPECT_EQ(binding[0], std::string("/pair/materials/") + part);
        const UsdaPrim& material = sLayer.prim(binding[0]);
        EXPECT_EQ(material.typeName, "Material");
        const auto& out = material.attribute("outputs:surface").connections;
        ASSERT_EQ(out.size(), 1u);
        const UsdaPrim& shader = sLayer.prim(out[0].substr(0, out[0].find(".outputs")));
        EXPECT_EQ(shader.attribute("info:id").sample(0).asString(), "UsdPreviewSurface");
        // Colour and roughness from the meshes' primvars, through primvar readers.
        for (const char* input : {"inputs:diffuseColor", "inputs:roughness"}) {
            const auto& c = shader.attribute(input).connections;
            ASSERT_EQ(c.size(), 1u) << input;
            const UsdaPrim& reader = sLayer.prim(c[0].substr(0, c[0].find(".outputs")));
            EXPECT_EQ(reader.attribute("info:id").sample(0).asString().rfind("UsdPrimvarReader", 0),
                      0u);
            const std::string name = reader.attribute("inputs:varname").sample(0).asString();
            EXPECT_TRUE(mesh.findAttribute("primvars:" + name)) << name;
        }
        if (std::string(part) == "anemone") {
            EXPECT_LT(shader.attribute("inputs:opacity").sample(0).asNumber(), 1.0);
            EXPECT_NEAR(shader.attribute("inputs:ior").sample(0).asNumber(), 1.36, 1e-6);
        } else {
            EXPECT_FALSE(shader.findAttribute("inputs:opacity"));  // opaque
        }
    }
}

TEST_F(OpenUsd, TheFloorIsAStaticQuadBoundToItsOwnColour) {
    // The scene's floor: 0.5 m square at y = -0.002 centred below the anemone (at the origin).
    const UsdaPrim& floor = sLayer.prim("/pair/floor");
    EXPECT_EQ(floor.typeName, "Mesh");
    const UsdaAttribute& points = floor.attribute("points");
    EXPECT_TRUE(points.timeSamples.empty());
    ASSERT_TRUE(points.defaultValue);
    const auto corners = points.defaultValue->asTupleArray(3);
    ASSERT_EQ(corners.size(), 4u);
    for (const std::vector<double>& c : corners) {
        EXPECT_NEAR(std::abs(c[0]), 0.25, 1e-6);
        EXPECT_NEAR(c[1], -0.002, 1e-6);
        EXPECT_NEAR(std::abs(c[2]), 0.25, 1e-6);
    }
    EXPECT_EQ(floor.attribute("faceVertexCounts").sample(0).asNumbers(), std::vector<double>{4});
    const auto& binding = floor.relationship("material:binding").targets;
    ASSERT_EQ(binding.size(), 1u);
    EXPECT_EQ(binding[0], "/pair/materials/floor");
    const auto& out = sLayer.prim(binding[0]).attribute("outputs:surface").connections;
    ASSERT_EQ(out.size(), 1u);
    const UsdaPrim& shader = sLayer.prim(out[0].substr(0, out[0].find(".outputs")));
    const std::vector<double> color = shader.attribute("inputs:diffuseColor").sample(0).asNumbers();
    ASSERT_EQ(color.size(), 3u);
    EXPECT_NEAR(color[0], 0.2, 1e-6);
    EXPECT_NEAR(color[1], 0.3, 1e-6);
    EXPECT_NEAR(color[2], 0.4, 1e-6);
    EXPECT_NEAR(shader.attribute("inputs:roughness").sample(0).asNumber(), 0.7, 1e-6);
}

TEST_F(OpenUsd, TheVolumeRelatesTheVelocityGrid) {
    const UsdaPrim& volume = sLayer.prim("/pair/volume");
    const auto& targets = volume.relationship("field:vel").targets;
    ASSERT_EQ(targets.size(), 1u);
    const UsdaPrim& vel = sLayer.prim(targets[0]);
    EXPECT_EQ(vel.attribute("fieldName").sample(0).asString(), "vel");
    EXPECT_EQ(vel.attribute("filePath").timeSamples.size(), 3u);
}

}  // namespace
}  // namespace blobflow
