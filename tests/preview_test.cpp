// Preview pictures: OpenVDB's level-set ray tracer on analytic level sets, written as PNG with
// libpng and decoded again with it; the camera frames the grid; contact sheets tile frames.
#include "exporters/io_error.h"
#include "exporters/png.h"
#include "pipeline/preview.h"
#include "tests/support/scratch_dir.h"

#include <gtest/gtest.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <stdexcept>

namespace blobflow {
namespace {

bool isBackground(const uint8_t* p) {
    return p[0] == kPreviewBackground[0] && p[1] == kPreviewBackground[1] &&
           p[2] == kPreviewBackground[2];
}

openvdb::FloatGrid::Ptr sphere(float radius, openvdb::Vec3f centre) {
    openvdb::initialize();
    return openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(radius, centre, 0.02f, 3.0f);
}

size_t surfacePixels(const RgbImage& image) {
    size_t n = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) n += isBackground(image.at(x, y)) ? 0 : 1;
    return n;
}

TEST(Preview, SphereIsFramedInTheMiddleOnTheBackground) {
    PreviewRenderSettings s;
    s.width = 160;
    s.height = 120;
    // Far from the origin: the camera frames the grid, wherever it is.
    const RgbImage image = renderLevelSet(*sphere(0.5f, {3.0f, -2.0f, 7.0f}), s);
    ASSERT_EQ(image.width, 160);
    ASSERT_EQ(image.height, 120);
    EXPECT_FALSE(isBackground(image.at(80, 60)));
    for (auto [x, y] : {std::pair{0, 0}, {159, 0}, {0, 119}, {159, 119}, {5, 60}, {154, 60}})
        EXPECT_TRUE(isBackground(image.at(x, y))) << x << "," << y;
    // A disc: its pixels cover a good part of the picture but not all of it.
    const double share = double(surfacePixels(image)) / (160.0 * 120.0);
    EXPECT_GT(share, 0.1);
    EXPECT_LT(share, 0.8);
    // Lit from above: the top of the disc is brighter than its bottom.
    int top = 0, bottom = 119;
    while (isBackground(image.at(80, top))) ++top;
    while (isBackground(image.at(80, bottom))) --bottom;
    EXPECT_GT(int(image.at(80, top + 3)[1]), int(image.at(80, bottom - 3)[1]));
}

TEST(Preview, ColourGridTintsTheSurface) {
    const auto grid = sphere(0.5f, {0, 0, 0});
    openvdb::Vec3SGrid::Ptr cd = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    cd->setTransform(grid->transform().copy());
    cd->topologyUnion(*grid);
    for (auto it = cd->beginValueOn(); it; ++it) it.setValue(openvdb::Vec3s(0.9f, 0.05f, 0.05f));
    PreviewRenderSettings s;
    s.width = s.height = 64;
    const RgbImage red = renderLevelSet(*grid, s, cd.get());
    const uint8_t* p = red.at(32, 32);
    EXPECT_GT(int(p[0]), 2 * int(p[1]));
    EXPECT_GT(int(p[0]), 2 * int(p[2]));
}

TEST(Preview, PngRoundTripThroughLibpngKeepsEveryPixel) {
    const test::ScratchDir scratch;
    PreviewRenderSettings s;
    s.width = 97;  // odd sizes: no row padding assumptions
    s.height = 31;
    const RgbImage image = renderLevelSet(*sphere(0.3f, {0, 0, 0}), s);
    const std::string path = scratch / "s.png";
    writePng(path, image);
    const RgbImage back = readPng(path);
    EXPECT_EQ(back.width, 97);
    EXPECT_EQ(back.height, 31);
    EXPECT_EQ(back.pixels, image.pixels);
    EXPECT_THROW(readPng(scratch / "missing.png"), IoError);
    EXPECT_THROW(writePng(scratch / "empty.png", RgbImage{}), std::invalid_argument);
}

TEST(Preview, RenderingIsDeterministicAtAnySampleCount) {
    PreviewRenderSettings s;
    s.width = s.height = 48;
    s.samples = 4;
    const auto grid = sphere(0.4f, {0, 0, 0});
    EXPECT_EQ(renderLevelSet(*grid, s).pixels, renderLevelSet(*grid, s).pixels);
}

TEST(Preview, EmptyGridIsAllBackgroundAndBadSettingsAreRefused) {
    openvdb::initialize();
    openvdb::FloatGrid::Ptr empty = openvdb::FloatGrid::create(0.06f);
    empty->setGridClass(openvdb::GRID_LEVEL_SET);
    PreviewRenderSettings s;
    s.width = s.height = 20;
    EXPECT_EQ(surfacePixels(renderLevelSet(*empty, s)), 0u);
    s.width = 8;
    EXPECT_THROW(renderLevelSet(*empty, s), std::invalid_argument);
    s.width = 20;
    s.samples = 0;
    EXPECT_THROW(renderLevelSet(*empty, s), std::invalid_argument);
    openvdb::FloatGrid::Ptr fog = openvdb::FloatGrid::create(0.0f);
    EXPECT_THROW(renderLevelSet(*fog, PreviewRenderSettings{}), std::invalid_argument);
}

TEST(ContactSheet, TilesRowByRowWithMargins) {
    std::vector<RgbImage> tiles;
    for (uint8_t i = 0; i < 5; ++i) tiles.emplace_back(10, 6, i, 100, 200);
    const RgbImage sheet = contactSheet(tiles);  // 3 columns, 2 rows
    EXPECT_EQ(sheet.width, 3 * (10 + 4) + 4);
    EXPECT_EQ(sheet.height, 2 * (6 + 4) + 4);
    EXPECT_EQ(sheet.at(4, 4)[0], 0);             // tile 0's first pixel
    EXPECT_EQ(sheet.at(4 + 14 * 2, 4)[0], 2);    // tile 2: third column
    EXPECT_EQ(sheet.at(4 + 14, 4 + 10)[0], 4);   // tile 4: second row, second column
    EXPECT_TRUE(isBackground(sheet.at(0, 0)));
    EXPECT_TRUE(isBackground(sheet.at(4 + 14 * 2, 4 + 10)));  // no sixth tile
    tiles.emplace_back(11, 6);
    EXPECT_THROW(contactSheet(tiles), std::invalid_argument);
    EXPECT_THROW(contactSheet({}), std::invalid_argument);
}

}  // namespace
}  // namespace blobflow
