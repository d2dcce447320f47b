// Preview pictures: OpenVDB's level-set ray tracer on analytic level sets, written as PNG with
// libpng and decoded again with it; the camera frames the grid; contact sheets tile frames.
#include "pipeline/tools/preview.h"

#include <gtest/gtest.h>
#include <openvdb/tools/Composite.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include "core/config_error.h"
#include "core/io_error.h"
#include "exporters/formats/vdb.h"
#include "exporters/pictures/movie.h"
#include "exporters/pictures/png.h"
#include "pipeline/run/cache.h"
#include "pipeline/stages/creature_labels.h"
#include "tests/support/scratch_dir.h"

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

/// A vector grid over the level set's active voxels (its transform), each of them `value`.
openvdb::Vec3SGrid::Ptr uniformVectorsOn(const openvdb::FloatGrid& levelSet,
                                         const openvdb::Vec3s& value) {
    openvdb::Vec3SGrid::Ptr g = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    g->setTransform(levelSet.transform().copy());
    g->topologyUnion(levelSet);
    for (auto it = g->beginValueOn(); it; ++it) it.setValue(value);
    return g;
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
    const openvdb::Vec3SGrid::Ptr cd = uniformVectorsOn(*grid, openvdb::Vec3s(0.9f, 0.05f, 0.05f));
    PreviewRenderSettings s;
    s.width = s.height = 64;
    const RgbImage red = renderLevelSet(*grid, s, cd.get());
    const uint8_t* p = red.at(32, 32);
    EXPECT_GT(int(p[0]), 2 * int(p[1]));
    EXPECT_GT(int(p[0]), 2 * int(p[2]));
}

/// A label grid of one part (0) over a grid's active voxels.
openvdb::FloatGrid::Ptr oneLabel(const openvdb::FloatGrid& grid) {
    openvdb::FloatGrid::Ptr labels = openvdb::FloatGrid::create(0.0f);
    labels->setTransform(grid.transform().copy());
    labels->topologyUnion(grid);
    return labels;
}

/// The mean brightness (0-255, green) of the picture's surface pixels.
double surfaceBrightness(const RgbImage& image) {
    double sum = 0.0;
    size_t n = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            if (!isBackground(image.at(x, y))) sum += image.at(x, y)[1], ++n;
    return n ? sum / double(n) : 0.0;
}

TEST(Preview, ATranslucentPartShowsTheBackgroundAttenuatedByItsThickness) {
    // Light grey tissue over the dark background: what passes through darkens the disc, the
    // more so the more the tissue attenuates over the thickness crossed.
    PreviewRenderSettings s;
    s.width = s.height = 96;
    const auto grid = sphere(0.5f, {0, 0, 0});
    const auto labels = oneLabel(*grid);
    Translucency clear, dense;
    clear.transmission = dense.transmission = 0.6;
    clear.attenuationColor = dense.attenuationColor = glm::vec3(0.2f);
    clear.attenuationDistance = 100.0;  // metres: nearly nothing lost over 1 m of tissue
    dense.attenuationDistance = 0.1;    // most lost
    const TranslucentParts opaque{labels.get(), {Translucency{}}};
    const TranslucentParts clearParts{labels.get(), {clear}}, denseParts{labels.get(), {dense}};
    const RgbImage solid = renderLevelSet(*grid, s, nullptr, &opaque);
    const RgbImage a = renderLevelSet(*grid, s, nullptr, &clearParts);
    const RgbImage b = renderLevelSet(*grid, s, nullptr, &denseParts);
    EXPECT_EQ(solid.pixels, renderLevelSet(*grid, s).pixels);  // opaque: as without parts
    EXPECT_EQ(surfacePixels(a), surfacePixels(solid));         // the same silhouette
    EXPECT_LT(surfaceBrightness(a), surfaceBrightness(solid) - 10.0);
    EXPECT_LT(surfaceBrightness(b), surfaceBrightness(a) - 5.0);
}

TEST(Preview, AdvectingAlongTheVelocitiesMovesTheSurface) {
    const auto grid = sphere(0.5f, {0, 0, 0});
    const openvdb::Vec3SGrid::Ptr vel = uniformVectorsOn(*grid, openvdb::Vec3s(2.0f, 0.0f, 0.0f));
    // 0.015 s at 2 m/s: the sphere moves 0.03 m (1.5 voxels, inside the band) along +x.
    const auto moved = advectedLevelSet(*grid, *vel, 0.015);
    openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> phi(*moved);
    EXPECT_NEAR(phi.wsSample(openvdb::Vec3d(0.53, 0, 0)), 0.0, 0.004);   // the new +x pole
    EXPECT_NEAR(phi.wsSample(openvdb::Vec3d(-0.47, 0, 0)), 0.0, 0.004);  // the new -x pole
    EXPECT_NEAR(phi.wsSample(openvdb::Vec3d(0.5, 0, 0)), -0.03, 0.004);  // the old pole: inside
    // At rest (zero velocity) the grid is unchanged.
    openvdb::Vec3SGrid::Ptr still = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    still->setTransform(grid->transform().copy());
    const auto same = advectedLevelSet(*grid, *still, 0.05);
    for (auto it = grid->cbeginValueOn(); it; ++it)
        ASSERT_NEAR(same->tree().getValue(it.getCoord()), *it, 1e-6);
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
    EXPECT_EQ(sheet.at(4, 4)[0], 0);            // tile 0's first pixel
    EXPECT_EQ(sheet.at(4 + 14 * 2, 4)[0], 2);   // tile 2: third column
    EXPECT_EQ(sheet.at(4 + 14, 4 + 10)[0], 4);  // tile 4: second row, second column
    EXPECT_TRUE(isBackground(sheet.at(0, 0)));
    EXPECT_TRUE(isBackground(sheet.at(4 + 14 * 2, 4 + 10)));  // no sixth tile
    tiles.emplace_back(11, 6);
    EXPECT_THROW(contactSheet(tiles), std::invalid_argument);
    EXPECT_THROW(contactSheet({}), std::invalid_argument);
}

// A cache of 3 frames with two parts: "small", a red sphere (radius 0.1 m) moving along +X by
// 0.1 m a frame from x = -0.1, and "big", a blue sphere (radius 0.6 m) at rest at x = 2.
struct TwoSphereCache {
    test::ScratchDir scratch;
    std::string dir = scratch / "cache";
    static constexpr float kVoxel = 0.02f;

    static openvdb::Vec3f smallCentre(int frame) {
        return {-0.1f + 0.1f * (frame - 1), 0.0f, 0.0f};
    }

    explicit TwoSphereCache(const std::string& subject = "") {
        CacheManifest m;
        m.name = "spheres";
        m.fps = 12;
        m.frameStart = 1;
        m.frameEnd = 3;
        m.voxelSize = kVoxel;
        m.parts = {"small", "big"};
        m.subject = subject;
        m.colors = true;
        writeManifest(dir, m);
        const CacheDir cache(dir, m.name);
        for (int f = 1; f <= 3; ++f) {
            auto small = sphere(0.1f, smallCentre(f));
            auto big = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
                0.6f, openvdb::Vec3f(2, 0, 0), kVoxel, 3.0f);
            auto surface = openvdb::tools::csgUnionCopy(*small, *big);
            surface->setName("surface");
            auto creature = openvdb::FloatGrid::create(0.0f);
            creature->setTransform(surface->transform().copy());
            creature->topologyUnion(*surface);
            creature->insertMeta(kCreatureNamesKey, openvdb::StringMetadata("small big"));
            auto cd = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
            cd->setTransform(surface->transform().copy());
            cd->topologyUnion(*surface);
            auto label = creature->getAccessor();
            auto colour = cd->getAccessor();
            for (auto it = surface->cbeginValueOn(); it; ++it) {
                const openvdb::Vec3d p = surface->indexToWorld(it.getCoord());
                const double toSmall = (p - smallCentre(f)).length() - 0.1;
                const double toBig = (p - openvdb::Vec3d(2, 0, 0)).length() - 0.6;
                const bool isBig = toBig < toSmall;
                label.setValue(it.getCoord(), isBig ? 1.0f : 0.0f);
                colour.setValue(it.getCoord(), isBig ? openvdb::Vec3s(0.05f, 0.05f, 0.9f)
                                                     : openvdb::Vec3s(0.9f, 0.05f, 0.05f));
            }
            VdbFrameGrids grids;
            grids.surface = surface.get();
            grids.color = cd.get();
            grids.creature = creature.get();
            VdbFrameInfo info;
            info.frame = f;
            info.timeSeconds = (f - 1) / m.fps;
            info.sceneName = m.name;
            writeVdbFrame(cache.vdbPath(f), grids, info);
        }
    }
};

bool isRed(const uint8_t* p) { return p[0] > 2 * p[1] + 10 && p[0] > 2 * p[2] + 10; }
bool isBlue(const uint8_t* p) { return p[2] > 2 * p[0] + 10 && p[2] > 2 * p[1] + 10; }

double share(const RgbImage& image, bool (*is)(const uint8_t*)) {
    size_t n = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) n += is(image.at(x, y)) ? 1 : 0;
    return double(n) / (double(image.width) * image.height);
}

/// The tiles of a contact sheet of `count` tiles of w x h (contactSheet's layout).
std::vector<RgbImage> tilesOf(const RgbImage& sheet, int count, int w, int h) {
    const int columns = int(std::ceil(std::sqrt(double(count))));
    std::vector<RgbImage> tiles;
    for (int i = 0; i < count; ++i) {
        RgbImage t(w, h);
        const int x0 = 4 + (i % columns) * (w + 4), y0 = 4 + (i / columns) * (h + 4);
        for (int y = 0; y < h; ++y) std::copy_n(sheet.at(x0, y0 + y), size_t(w) * 3, t.at(0, y));
        tiles.push_back(std::move(t));
    }
    return tiles;
}

PreviewRequest sheetRequest(const std::string& png, const std::string& lookAt = "") {
    PreviewRequest r;
    r.sheet = true;
    r.lookAt = lookAt;
    r.pngPath = png;
    r.settings.width = 96;
    r.settings.height = 72;
    r.settings.samples = 1;
    return r;
}

/// A movie of `frames` alone, no sheet, looking at the small sphere.
PreviewRequest movieRequest(const std::string& movie, FrameRange frames) {
    PreviewRequest r = sheetRequest("", "small");
    r.sheet = false;
    r.moviePath = movie;
    r.frames = frames;
    return r;
}

TEST(PreviewCamera, LookAtAPartFramesItOverEveryFrameWithOneCamera) {
    openvdb::initialize();
    const TwoSphereCache c;
    const std::string png = c.scratch / "small.png";
    const PreviewResult r = runPreview(c.dir, sheetRequest(png, "small"));
    EXPECT_EQ(r.frames, (std::vector<int>{1, 2, 3}));
    // The small sphere's box over the 3 frames: x in [-0.2, 0.2], y and z in [-0.1, 0.1],
    // to within the voxels of the band (a voxel and a half).
    const double tol = 1.5 * TwoSphereCache::kVoxel;
    EXPECT_NEAR(r.subjectBox.min().x(), -0.2, tol);
    EXPECT_NEAR(r.subjectBox.max().x(), 0.2, tol);
    EXPECT_NEAR(r.subjectBox.min().y(), -0.1, tol);
    EXPECT_NEAR(r.subjectBox.max().z(), 0.1, tol);
    EXPECT_NEAR(r.target.x(), 0.0, tol);
    const std::vector<RgbImage> tiles = tilesOf(readPng(png), 3, 96, 72);
    for (const RgbImage& t : tiles) {
        // A sphere of a fifth of the box's width: a fair share, not a speck, not the whole.
        const double red = share(t, isRed);
        EXPECT_GT(red, 0.04);
        EXPECT_LT(red, 0.5);
    }
    // One camera: the sphere moves across the picture, left to right.
    const auto meanX = [](const RgbImage& t) {
        double sum = 0, n = 0;
        for (int y = 0; y < t.height; ++y)
            for (int x = 0; x < t.width; ++x)
                if (isRed(t.at(x, y))) sum += x, n += 1;
        return sum / n;
    };
    EXPECT_LT(meanX(tiles[0]) + 5, meanX(tiles[1]));
    EXPECT_LT(meanX(tiles[1]) + 5, meanX(tiles[2]));
    EXPECT_NE(tiles[0].pixels, tiles[1].pixels);
    EXPECT_NE(tiles[1].pixels, tiles[2].pixels);
}

TEST(PreviewCamera, DefaultFramesEveryPartAndKeepsTheStillOneStill) {
    openvdb::initialize();
    const TwoSphereCache c;
    const std::string png = c.scratch / "all.png";
    const PreviewResult r = runPreview(c.dir, sheetRequest(png));
    EXPECT_NEAR(r.subjectBox.max().x(), 2.6, 1.5 * TwoSphereCache::kVoxel);
    const std::vector<RgbImage> tiles = tilesOf(readPng(png), 3, 96, 72);
    EXPECT_GT(share(tiles[0], isBlue), 0.05);
    EXPECT_GT(share(tiles[0], isRed), 0.0);
    // The still sphere covers the same pixels in every tile (where the moving one is not).
    size_t differ = 0, blue = 0;
    for (int y = 0; y < 72; ++y)
        for (int x = 0; x < 96; ++x) {
            const bool red0 = isRed(tiles[0].at(x, y)), red2 = isRed(tiles[2].at(x, y));
            if (red0 || red2) continue;
            blue += isBlue(tiles[0].at(x, y));
            differ += isBlue(tiles[0].at(x, y)) != isBlue(tiles[2].at(x, y));
        }
    EXPECT_GT(blue, 100u);
    EXPECT_EQ(differ, 0u);
    EXPECT_NE(tiles[0].pixels, tiles[2].pixels);
}

TEST(PreviewCamera, TheScenesSubjectIsTheDefaultAndAPointIsTheTarget) {
    openvdb::initialize();
    const TwoSphereCache c("small");
    const PreviewResult byDefault = runPreview(c.dir, sheetRequest(c.scratch / "d.png"));
    const PreviewResult named = runPreview(c.dir, sheetRequest(c.scratch / "n.png", "/small"));
    EXPECT_EQ(byDefault.subjectBox, named.subjectBox);
    EXPECT_EQ(readPng(c.scratch / "d.png").pixels, readPng(c.scratch / "n.png").pixels);
    const PreviewResult point = runPreview(c.dir, sheetRequest(c.scratch / "p.png", "2,0,0.5"));
    EXPECT_EQ(point.target, openvdb::Vec3d(2, 0, 0.5));
    PreviewRequest far = sheetRequest(c.scratch / "f.png", "small");
    far.settings.distance = 3 * named.distance;
    runPreview(c.dir, far);
    // Three times as far: a third as wide, a ninth of the area.
    const double ratio =
        share(readPng(c.scratch / "n.png"), isRed) / share(readPng(c.scratch / "f.png"), isRed);
    EXPECT_GT(ratio, 7.0);
    EXPECT_LT(ratio, 11.0);
}

// A node of the scene under a transform: its box is where the transform puts it, as the
// transform's own box (the same matrix, applied the same way), at the analytic place.
TEST(PreviewCamera, ANodeUnderATransformIsFramedWhereTheTransformPutsIt) {
    openvdb::initialize();
    const TwoSphereCache c;
    const std::string scene = c.scratch / "moved.json";
    std::ofstream(scene) << R"({"name": "moved", "fps": 12, "frames": {"start": 1, "end": 3},
      "voxel_size": 0.02,
      "tree": {"type": "union", "children": [
        {"type": "transform", "translate": [1, 0, 0], "rotate_axis": [0, 1, 0],
         "rotate_degrees": 90,
         "children": [{"type": "union", "children": [
           {"type": "point", "radius": 0.1, "strength": 1.0, "center": [0.5, 0, 0]}]}]},
        {"type": "point", "radius": 0.1, "strength": 1.0, "center": [2, 0, 0]}]}})";
    CacheManifest m = readManifest(c.dir);
    m.sceneFile = scene;
    writeManifest(c.dir, m);
    const PreviewResult node = runPreview(
        c.dir, sheetRequest(c.scratch / "n.png", "/tree/children/0/children/0/children/0"));
    const PreviewResult transform =
        runPreview(c.dir, sheetRequest(c.scratch / "t.png", "/tree/children/0"));
    EXPECT_EQ(node.subjectBox, transform.subjectBox);
    // (0.5, 0, 0) turned 90 degrees about +Y is (0, 0, -0.5); moved by +X, (1, 0, -0.5).
    const openvdb::Vec3d centre = node.subjectBox.getCenter();
    EXPECT_NEAR(centre.x(), 1.0, 1e-9);
    EXPECT_NEAR(centre.y(), 0.0, 1e-9);
    EXPECT_NEAR(centre.z(), -0.5, 1e-9);
    EXPECT_LT(node.subjectBox.extents().x(), 0.5);  // the blob's box, not the scene's
    EXPECT_GT(node.subjectBox.extents().x(), 0.1);
}

TEST(PreviewCamera, BadSubjectsAndAnglesAreRefused) {
    openvdb::initialize();
    const TwoSphereCache c;
    for (const char* bad :
         {"medium", "/medium", "/small/arm", "1,2", "1,2,x", "/tree/children/0"}) {
        try {
            runPreview(c.dir, sheetRequest(c.scratch / "x.png", bad));
            ADD_FAILURE() << bad;
        } catch (const ConfigError& e) {
            EXPECT_NE(std::string(e.what()).find("--look-at"), std::string::npos) << e.what();
        }
    }
    PreviewRequest r = sheetRequest(c.scratch / "x.png");
    r.settings.elevationDegrees = 90;
    EXPECT_THROW(runPreview(c.dir, r), ConfigError);
    r.settings.elevationDegrees = 0;
    r.settings.fovDegrees = 0.5;
    EXPECT_THROW(runPreview(c.dir, r), ConfigError);
    EXPECT_FALSE(fileExists(c.scratch / "x.png"));
}

/// Runs a command, returns its standard output.
std::string commandOutput(const std::string& command) {
    std::string out;
    FILE* p = popen(command.c_str(), "r");
    if (!p) return out;
    char buf[4096];
    for (size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    pclose(p);
    return out;
}

/// ffprobe's "width,height,frames" of a movie's video stream, counted by decoding it.
std::string probe(const std::string& movie) {
    std::string s = commandOutput(
        "ffprobe -v error -count_frames -select_streams v:0 "
        "-show_entries stream=width,height,nb_read_frames -of csv=p=0 '" +
        movie + "'");
    while (!s.empty() && (s.back() == '\n' || s.back() == ',')) s.pop_back();
    return s;
}

TEST(PreviewMovie, Mp4DecodesBackToTheRenderedFrames) {
    openvdb::initialize();
    const TwoSphereCache c;
    PreviewRequest r = sheetRequest(c.scratch / "sheet.png", "small");
    r.moviePath = c.scratch / "m.mp4";
    size_t calls = 0;
    r.progress = [&](size_t done, size_t total) {
        EXPECT_EQ(done, ++calls);
        EXPECT_EQ(total, 3u);
    };
    runPreview(c.dir, r);
    EXPECT_EQ(calls, 3u);
    ASSERT_EQ(probe(r.moviePath), "96,72,3");
    // Decoded by ffmpeg, each frame is close to its tile of the sheet (H.264 is lossy).
    const std::string raw =
        commandOutput("ffmpeg -v error -i '" + r.moviePath + "' -f rawvideo -pix_fmt rgb24 -");
    ASSERT_EQ(raw.size(), 3u * 96 * 72 * 3);
    const std::vector<RgbImage> tiles = tilesOf(readPng(r.pngPath), 3, 96, 72);
    for (int i = 0; i < 3; ++i) {
        double diff = 0;
        for (size_t k = 0; k < tiles[i].pixels.size(); ++k)
            diff += std::abs(int(uint8_t(raw[i * tiles[i].pixels.size() + k])) -
                             int(tiles[i].pixels[k]));
        EXPECT_LT(diff / double(tiles[i].pixels.size()), 6.0) << "frame " << i;
    }
    EXPECT_FALSE(fileExists(r.moviePath + ".tmp." + std::to_string(getpid())));
}

TEST(PreviewMovie, GifAndTurntableHaveTheirFrameCounts) {
    openvdb::initialize();
    const TwoSphereCache c;
    PreviewRequest r = movieRequest(c.scratch / "m.gif", FrameRange{1, 2});
    runPreview(c.dir, r);
    EXPECT_EQ(probe(r.moviePath), "96,72,2");
    // A turntable of 5 steps of frame 2; the big sphere turns round the small one.
    r.moviePath = c.scratch / "turn.mp4";
    r.frames = FrameRange{2, 2};
    r.turntable = 5;
    r.lookAt = "";
    const PreviewResult t = runPreview(c.dir, r);
    EXPECT_EQ(t.frames, std::vector<int>{2});
    EXPECT_EQ(t.pictures, 5);
    EXPECT_EQ(probe(r.moviePath), "96,72,5");
}

TEST(PreviewMovie, AFailingEncoderIsAnIoErrorAndLeavesNoFile) {
    openvdb::initialize();
    const TwoSphereCache c;
    PreviewRequest r = movieRequest(c.scratch / "m.mp4", FrameRange{1, 3});
    setenv("BLOBFLOW_FFMPEG", "false", 1);  // exits 1 at once
    EXPECT_THROW(runPreview(c.dir, r), IoError);
    setenv("BLOBFLOW_FFMPEG", "/nonexistent/ffmpeg", 1);
    try {
        runPreview(c.dir, r);
        ADD_FAILURE();
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos) << e.what();
    }
    unsetenv("BLOBFLOW_FFMPEG");
    EXPECT_FALSE(fileExists(r.moviePath));
    EXPECT_THROW(MovieWriter(c.scratch / "m.avi", 16, 16, 24), std::invalid_argument);
}

}  // namespace
}  // namespace blobflow
