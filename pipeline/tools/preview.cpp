#include "pipeline/tools/preview.h"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/RayTracer.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "core/config_error.h"
#include "core/io_error.h"
#include "exporters/formats/vdb.h"
#include "exporters/pictures/movie.h"
#include "nodes/operators/transform.h"
#include "pipeline/config/scene.h"
#include "pipeline/run/cache.h"
#include "pipeline/run/stages.h"
#include "pipeline/run/verify.h"
#include "pipeline/stages/creature_labels.h"

namespace blobflow {

namespace {

using openvdb::Vec3R;
using openvdb::tools::Film;

constexpr double kFocalLengthMm = 50.0;
constexpr double kApertureMm = 41.2136;  // Houdini's default camera, as OpenVDB's
constexpr double kAmbient = 0.25;
constexpr double kPi = 3.14159265358979323846;

/// Lambertian shading under one directional light plus ambient; colour from a Cd grid if any;
/// a translucent part's share of light from the background behind it, attenuated by the
/// thickness its ray crosses (traced on through the level set to its far side).
class HeadLightShader : public openvdb::tools::BaseShader {
public:
    HeadLightShader(const Vec3R& towardLight, const openvdb::Vec3SGrid* color,
                    const openvdb::FloatGrid& levelSet, const TranslucentParts* translucent,
                    const Film::RGBA& background)
        : mLight(towardLight),
          mColor(color),
          mLevelSet(levelSet),
          mTranslucent(translucent),
          mBackground(background) {
        accessors();
    }
    HeadLightShader(const HeadLightShader& o)
        : mLight(o.mLight),
          mColor(o.mColor),
          mLevelSet(o.mLevelSet),
          mTranslucent(o.mTranslucent),
          mBackground(o.mBackground) {
        accessors();  // one set a thread
    }
    Film::RGBA operator()(const Vec3R& xyz, const Vec3R& normal,
                          const Vec3R& rayDir) const override {
        openvdb::Vec3s albedo(0.72f, 0.72f, 0.70f);
        if (mColor) {
            const openvdb::Vec3R ijk = mColor->transform().worldToIndex(xyz);
            albedo = mAcc->getValue(openvdb::Coord::round(ijk));
        }
        const double lit = kAmbient + (1.0 - kAmbient) * std::max(0.0, normal.dot(mLight));
        Film::RGBA out(float(albedo[0] * lit), float(albedo[1] * lit), float(albedo[2] * lit));
        const Translucency* t = translucencyAt(xyz);
        if (!t) return out;
        // Through the part to its far side: the thickness crossed, then Beer-Lambert.
        const double thickness = thicknessAlong(xyz, rayDir.unit());
        const float share = float(t->transmission);
        for (int c = 0; c < 3; ++c) {
            const double tint =
                t->attenuationDistance > 0.0
                    ? std::pow(double(t->attenuationColor[c]), thickness / t->attenuationDistance)
                    : 1.0;
            float& channel = c == 0 ? out.r : c == 1 ? out.g : out.b;
            const float behind = c == 0 ? mBackground.r : c == 1 ? mBackground.g : mBackground.b;
            channel = (1.0f - share) * channel + share * float(tint) * behind;
        }
        return out;
    }
    BaseShader* copy() const override { return new HeadLightShader(*this); }

private:
    void accessors() {
        if (mColor) mAcc.emplace(mColor->getConstAccessor());
        if (mTranslucent && mTranslucent->labels)
            mLabels.emplace(mTranslucent->labels->getConstAccessor());
        mPhi.emplace(mLevelSet);
    }
    /// The translucency of the part at p, or null where it is opaque.
    const Translucency* translucencyAt(const Vec3R& p) const {
        if (!mLabels) return nullptr;
        const openvdb::Vec3R ijk = mTranslucent->labels->transform().worldToIndex(p);
        const long label = std::lround(mLabels->getValue(openvdb::Coord::round(ijk)));
        if (label < 0 || size_t(label) >= mTranslucent->byLabel.size()) return nullptr;
        const Translucency& t = mTranslucent->byLabel[size_t(label)];
        return t.translucent() ? &t : nullptr;
    }
    /// Metres from p, on the surface, along `dir` to where the level set turns positive again
    /// (half-voxel steps, at most the band's background of steps beyond the grid's box).
    double thicknessAlong(const Vec3R& p, const Vec3R& dir) const {
        const double step = 0.5 * mLevelSet.voxelSize()[0];
        for (int i = 1; i < 4096; ++i) {
            const Vec3R q = p + dir * (step * i);
            if (mPhi->wsSample(q) > 0.0f) return step * i;
        }
        return step * 4096;
    }

    Vec3R mLight;
    const openvdb::Vec3SGrid* mColor;
    const openvdb::FloatGrid& mLevelSet;
    const TranslucentParts* mTranslucent;
    Film::RGBA mBackground;
    mutable std::optional<openvdb::Vec3SGrid::ConstAccessor> mAcc;
    mutable std::optional<openvdb::FloatGrid::ConstAccessor> mLabels;
    mutable std::optional<
        openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler>>
        mPhi;
};

uint8_t toSrgbByte(float linear) {
    const double c = std::clamp(double(linear), 0.0, 1.0);
    const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
    return static_cast<uint8_t>(std::lround(s * 255.0));
}

float fromSrgbByte(uint8_t byte) {
    const double s = byte / 255.0;
    return float(s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4));
}

void checkSettings(const PreviewRenderSettings& s) {
    if (s.width < 16 || s.width > 8192 || s.height < 16 || s.height > 8192)
        throw std::invalid_argument("preview: image size " + std::to_string(s.width) + " x " +
                                    std::to_string(s.height) + " is outside 16..8192");
    if (s.samples < 1 || s.samples > 64)
        throw std::invalid_argument("preview: samples must be in 1..64, got " +
                                    std::to_string(s.samples));
    if (!std::isfinite(s.azimuthDegrees))
        throw std::invalid_argument("preview: the azimuth must be a finite number of degrees");
    if (!(s.elevationDegrees >= -89.0 && s.elevationDegrees <= 89.0))
        throw std::invalid_argument("preview: the elevation must be in -89..89 degrees");
    if (s.fovDegrees && !(*s.fovDegrees >= 1.0 && *s.fovDegrees <= 170.0))
        throw std::invalid_argument("preview: the field of view must be in 1..170 degrees");
    if (s.distance && !(*s.distance > 0.0 && std::isfinite(*s.distance)))
        throw std::invalid_argument("preview: the distance must be > 0 metres");
}

/// Unit vector from the target towards the camera.
Vec3R viewDirection(const PreviewRenderSettings& s) {
    const double az = s.azimuthDegrees * kPi / 180.0, el = s.elevationDegrees * kPi / 180.0;
    return Vec3R(std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el));
}

/// Tangents of the half fields of view, across and up.
std::pair<double, double> halfFieldTangents(const PreviewRenderSettings& s) {
    const double tanX = s.fovDegrees ? std::tan(0.5 * *s.fovDegrees * kPi / 180.0)
                                     : 0.5 * kApertureMm / kFocalLengthMm;
    return {tanX, tanX * double(s.height) / double(s.width)};
}

ConfigError badInput(const std::string& file, const std::string& message) {
    Diagnostic d;
    d.file = file;
    d.message = message;
    return ConfigError({d});
}

}  // namespace

double framingDistance(const openvdb::BBoxd& box, const openvdb::Vec3d& target,
                       const PreviewRenderSettings& settings) {
    if (box.empty()) throw std::invalid_argument("preview: nothing to frame (an empty box)");
    const Vec3R view = viewDirection(settings);
    const Vec3R right = Vec3R(0.0, 1.0, 0.0).cross(view).unit();
    const Vec3R up = view.cross(right);
    const auto [tanX, tanY] = halfFieldTangents(settings);
    double distance = 1e-6;
    for (int i = 0; i < 8; ++i) {
        const Vec3R corner((i & 1 ? box.max() : box.min()).x(), (i & 2 ? box.max() : box.min()).y(),
                           (i & 4 ? box.max() : box.min()).z());
        const Vec3R p = corner - target;
        const double toward = p.dot(view);  // towards the camera
        distance = std::max({distance, toward + 1.1 * std::abs(p.dot(right)) / tanX,
                             toward + 1.1 * std::abs(p.dot(up)) / tanY});
    }
    return distance;
}

openvdb::BBoxd worldBounds(const openvdb::GridBase& grid) {
    const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
    if (box.empty()) return openvdb::BBoxd();
    // Voxel centres widened by half a voxel: the box the voxels cover.
    return grid.transform().indexToWorld(
        openvdb::BBoxd(box.min().asVec3d() - Vec3R(0.5), box.max().asVec3d() + Vec3R(0.5)));
}

RgbImage renderLevelSet(const openvdb::FloatGrid& levelSet, const PreviewRenderSettings& settings,
                        const openvdb::Vec3SGrid* color, const TranslucentParts* translucent) {
    checkSettings(settings);
    if (levelSet.getGridClass() != openvdb::GRID_LEVEL_SET)
        throw std::invalid_argument("preview: grid \"" + levelSet.getName() +
                                    "\" is not a level set");
    const float bg[3] = {fromSrgbByte(kPreviewBackground[0]), fromSrgbByte(kPreviewBackground[1]),
                         fromSrgbByte(kPreviewBackground[2])};
    Film film(size_t(settings.width), size_t(settings.height), Film::RGBA(bg[0], bg[1], bg[2]));
    const openvdb::BBoxd box = settings.frameBox ? *settings.frameBox : worldBounds(levelSet);
    if (!box.empty() && levelSet.activeVoxelCount() > 0) {
        const Vec3R centre = settings.target ? *settings.target : box.getCenter();
        const double radius = std::max(0.5 * box.extents().length(), 1e-6);
        const Vec3R view = viewDirection(settings);
        const Vec3R right = Vec3R(0.0, 1.0, 0.0).cross(view).unit();
        const double distance =
            settings.distance ? *settings.distance : framingDistance(box, centre, settings);
        const Vec3R eye = centre + view * distance;
        // Far enough for the whole grid, not only the box framed (the star behind the anemone).
        const openvdb::BBoxd all = worldBounds(levelSet);
        const double farthest = std::max(distance + 4.0 * radius,
                                         (eye - all.getCenter()).length() + all.extents().length());
        const double focalMm = settings.fovDegrees
                                   ? 0.5 * kApertureMm / halfFieldTangents(settings).first
                                   : kFocalLengthMm;
        openvdb::tools::PerspectiveCamera camera(film, Vec3R(0.0), eye, focalMm, kApertureMm,
                                                 1e-3 * distance, farthest);
        camera.lookAt(centre, Vec3R(0.0, 1.0, 0.0));
        // Key light from above and to the left of the camera.
        const Vec3R light = (view + Vec3R(0.0, 0.6, 0.0) - 0.4 * right).unit();
        const HeadLightShader shader(light, color, levelSet, translucent,
                                     Film::RGBA(bg[0], bg[1], bg[2]));
        openvdb::tools::LevelSetRayTracer<openvdb::FloatGrid> tracer(levelSet, shader, camera,
                                                                     size_t(settings.samples));
        tracer.render(true);
    }
    RgbImage image(settings.width, settings.height);
    for (int y = 0; y < settings.height; ++y)
        for (int x = 0; x < settings.width; ++x) {
            const Film::RGBA& p = film.pixel(size_t(x), size_t(y));
            uint8_t* out = image.at(x, y);
            out[0] = toSrgbByte(p.r);
            out[1] = toSrgbByte(p.g);
            out[2] = toSrgbByte(p.b);
        }
    return image;
}

openvdb::FloatGrid::Ptr advectedLevelSet(const openvdb::FloatGrid& levelSet,
                                         const openvdb::Vec3SGrid& velocity, double seconds) {
    openvdb::FloatGrid::Ptr out = levelSet.deepCopy();
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(out->tree());
    const openvdb::math::Transform& xf = levelSet.transform();
    leaves.foreach ([&](openvdb::FloatTree::LeafNodeType& leaf, size_t) {
        openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> phi(levelSet);
        openvdb::tools::GridSampler<openvdb::Vec3SGrid, openvdb::tools::BoxSampler> vel(velocity);
        for (auto v = leaf.beginValueOn(); v; ++v) {
            const openvdb::Vec3d x = xf.indexToWorld(v.getCoord());
            v.setValue(phi.wsSample(x - openvdb::Vec3d(vel.wsSample(x)) * seconds));
        }
    });
    return out;
}

RgbImage contactSheet(const std::vector<RgbImage>& tiles, int columns) {
    if (tiles.empty()) throw std::invalid_argument("contactSheet: no images");
    const int w = tiles[0].width, h = tiles[0].height, n = int(tiles.size());
    for (const RgbImage& t : tiles)
        if (t.width != w || t.height != h)
            throw std::invalid_argument("contactSheet: images of different sizes");
    if (columns <= 0) columns = int(std::ceil(std::sqrt(double(n))));
    columns = std::min(columns, n);
    const int rows = (n + columns - 1) / columns;
    constexpr int kMargin = 4;
    RgbImage sheet(columns * (w + kMargin) + kMargin, rows * (h + kMargin) + kMargin,
                   kPreviewBackground[0], kPreviewBackground[1], kPreviewBackground[2]);
    for (int i = 0; i < n; ++i) {
        const int x0 = kMargin + (i % columns) * (w + kMargin);
        const int y0 = kMargin + (i / columns) * (h + kMargin);
        for (int y = 0; y < h; ++y)
            std::copy_n(tiles[i].at(0, y), size_t(w) * 3, sheet.at(x0, y0 + y));
    }
    return sheet;
}

namespace {

/// What --look-at resolved to.
struct Subject {
    enum Kind { kSurface, kParts, kNode, kPoint } kind = kSurface;
    std::vector<std::string> parts;  ///< kParts: part names (creature grid labels)
    std::string pointer;             ///< kNode: the node's JSON pointer
    openvdb::Vec3d point;            ///< kPoint
    std::string what;                ///< for messages
};

/// The default subject: the scene's, else its creatures, else the whole surface.
Subject defaultSubject(const CacheManifest& m);

/// A part name or JSON pointer as a subject (the scene's "subject" takes the same).
Subject namedSubject(const CacheManifest& m, const std::string& name, const std::string& field) {
    Subject s;
    s.what = name;
    std::string part = name;
    if (!name.empty() && name[0] == '/') {
        const std::string first = name.substr(1, name.find('/', 1) - 1);
        if (name.find('/', 1) != std::string::npos && first == "tree") {
            s.kind = Subject::kNode;
            s.pointer = name;
            return s;
        }
        if (name.find('/', 1) != std::string::npos)
            throw badInput(field, "\"" + name +
                                      "\": expected a part (/anemone, /starfish, /tree) "
                                      "or a node under /tree");
        part = first;
    }
    if (m.parts.empty() && part == "tree") return s;  // a scene without creatures: all tree
    if (std::find(m.parts.begin(), m.parts.end(), part) == m.parts.end()) {
        std::string known;
        for (const std::string& p : m.parts) known += (known.empty() ? "" : ", ") + p;
        throw badInput(field, "\"" + name + "\": the cache has no such part (its parts: " +
                                  (known.empty() ? "none, it has no creatures" : known) +
                                  "); give a part, a JSON pointer of a node or a point x,y,z");
    }
    s.kind = Subject::kParts;
    s.parts = {part};
    return s;
}

Subject defaultSubject(const CacheManifest& m) {
    if (!m.subject.empty()) return namedSubject(m, m.subject, m.sceneFile + " (subject)");
    Subject s;
    s.what = "the scene";
    for (const std::string& p : m.parts)
        if (p != "tree") s.parts.push_back(p);
    if (!s.parts.empty()) {
        s.kind = Subject::kParts;
        s.what = "the creatures";
    }
    return s;
}

Subject parseSubject(const CacheManifest& m, const std::string& lookAt) {
    if (lookAt.empty()) return defaultSubject(m);
    if (lookAt.find(',') != std::string::npos) {
        std::istringstream in(lookAt);
        double v[3];
        char comma1 = 0, comma2 = 0;
        in >> v[0] >> comma1 >> v[1] >> comma2 >> v[2];
        if (!in || comma1 != ',' || comma2 != ',' || !(in >> std::ws).eof() ||
            !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
            throw badInput("--look-at", "\"" + lookAt + "\": expected a point x,y,z in metres");
        Subject s = defaultSubject(m);
        s.point = openvdb::Vec3d(v[0], v[1], v[2]);
        s.what = "the point " + lookAt;  // the default subject's box, framed around the point
        return s;
    }
    return namedSubject(m, lookAt, "--look-at");
}

/// The template at `pointer`, with its ancestors (outermost first) in `above`; null when there
/// is none.
const NodeTemplate* findNode(const NodeTemplate& n, const std::string& pointer,
                             std::vector<const NodeTemplate*>& above) {
    if (n.path == pointer) return &n;
    above.push_back(&n);
    for (const NodeTemplate& c : n.children)
        if (const NodeTemplate* found = findNode(c, pointer, above)) return found;
    above.pop_back();
    return nullptr;
}

/// The matrix of a posed `transform` node (under the material wrapper a node's own material
/// adds, if any). @throw std::logic_error if there is no AffineTransform on its single-child
/// spine (a transform template always builds one).
const glm::dmat4& matrixOfPosedTransform(const Node& posed) {
    for (const Node* n = &posed; n;) {
        if (n->kind() == NodeKind::Transform)
            return static_cast<const AffineTransform*>(n)->worldFromLocal();
        const auto children = n->children();
        n = children.size() == 1 ? children[0].get() : nullptr;
    }
    throw std::logic_error("preview: a posed transform node without its affine transform");
}

/// Box of the surface voxels (within a voxel of the zero crossing) labelled by one of `parts`.
openvdb::BBoxd partBounds(const VdbFrame& frame, const std::vector<std::string>& parts,
                          const std::string& path) {
    if (!frame.creature) throw CacheFileError(path + ": no \"creature\" grid to find the parts in");
    std::vector<std::string> names;
    if (auto meta = frame.creature->getMetadata<openvdb::StringMetadata>(kCreatureNamesKey)) {
        std::istringstream in(meta->value());
        for (std::string n; in >> n;) names.push_back(n);
    }
    std::vector<float> labels;
    for (size_t i = 0; i < names.size(); ++i)
        if (std::find(parts.begin(), parts.end(), names[i]) != parts.end())
            labels.push_back(float(i));
    const float band = float(frame.surface->voxelSize()[0]);
    auto surface = frame.surface->getConstAccessor();
    openvdb::CoordBBox box;
    for (auto it = frame.creature->cbeginValueOn(); it; ++it)
        if (std::find(labels.begin(), labels.end(), *it) != labels.end() &&
            std::abs(surface.getValue(it.getCoord())) <= band)
            box.expand(it.getCoord());
    if (box.empty()) return openvdb::BBoxd();
    return frame.surface->transform().indexToWorld(
        openvdb::BBoxd(box.min().asVec3d() - Vec3R(0.5), box.max().asVec3d() + Vec3R(0.5)));
}

/// Runs body(i) for every i in [begin, end) in parallel; then rethrows the exception of the lowest
/// i that threw, if any: the same error at any thread count, and no task is cancelled midway (a
/// damaged frame must not leave the frames read beside it half released).
/// `after`, if given, runs after each body, whether it threw or not.
void forEachIndex(size_t begin, size_t end, const std::function<void(size_t)>& body,
                  const std::function<void()>& after = {}) {
    std::vector<std::exception_ptr> errors(end - begin);
    tbb::parallel_for(begin, end, [&](size_t i) {
        try {
            body(i);
        } catch (...) {
            errors[i - begin] = std::current_exception();
        }
        if (after) after();
    });
    for (const std::exception_ptr& e : errors)
        if (e) std::rethrow_exception(e);
}

/// Runs body(i) for i in [0, n), in parallel batches of about the machine's width, and then
/// done(i) for each in order on the calling thread (the movie's frames must arrive in order).
void inOrderedBatches(size_t n, const std::function<void(size_t)>& body,
                      const std::function<void(size_t)>& done) {
    const size_t batch = size_t(std::max(1, 2 * tbb::this_task_arena::max_concurrency()));
    for (size_t begin = 0; begin < n; begin += batch) {
        const size_t end = std::min(n, begin + batch);
        forEachIndex(begin, end, body);
        for (size_t i = begin; i < end; ++i) done(i);
    }
}

}  // namespace

SubjectView subjectOverFrames(const std::string& dir, const std::string& lookAt,
                              const std::vector<int>& frames,
                              const std::function<void(size_t, size_t)>& progress) {
    const CacheManifest m = readManifest(dir);
    const CacheReader reader(dir, m);
    const CacheDir& cache = reader.cache();
    const Subject subject = parseSubject(m, lookAt);
    std::optional<Scene> scene;
    const NodeTemplate* node = nullptr;
    std::vector<const NodeTemplate*> transforms;  // above the node, outermost first
    if (subject.kind == Subject::kNode) {
        if (m.sceneFile.empty() || !fileExists(m.sceneFile))
            throw badInput("--look-at", "\"" + subject.pointer +
                                            "\": a node is posed from the "
                                            "scene file the cache names (\"" +
                                            m.sceneFile + "\"), which cannot be read from here");
        scene = loadScene(m.sceneFile);
        std::vector<const NodeTemplate*> above;
        node = scene->root.type ? findNode(scene->root, subject.pointer, above) : nullptr;
        if (!node)
            throw badInput("--look-at", "\"" + subject.pointer + "\": no node at this pointer in " +
                                            m.sceneFile);
        // Operators leave their children where they are; transforms move the subject's box
        // with them; a warp would bend it, so is refused.
        for (const NodeTemplate* a : above) {
            if (a->type->name == "transform")
                transforms.push_back(a);
            else if (!a->type->params.empty())
                throw badInput("--look-at", "\"" + subject.pointer + "\": the " + a->type->name +
                                                " node above it (" + a->path +
                                                ") moves it in ways a box cannot follow; look "
                                                "at that node, a part or a point instead");
        }
    }
    std::vector<openvdb::BBoxd> boxes(frames.size());
    std::mutex progressMutex;
    size_t done = 0;
    const auto advance = [&]() {
        if (!progress) return;
        std::lock_guard<std::mutex> lock(progressMutex);
        progress(++done, frames.size());
    };
    forEachIndex(
        0, frames.size(),
        [&](size_t i) {
            if (node) {
                const double t = m.timeOfFrame(frames[i]);
                glm::dmat4 worldFromNode(1.0);
                for (const NodeTemplate* a : transforms)
                    worldFromNode = worldFromNode * matrixOfPosedTransform(*a->pose(t));
                Box3 b = node->pose(t)->bounds();
                if (!transforms.empty() && !b.empty()) b = transformBox(worldFromNode, b);
                if (!b.empty())
                    boxes[i] = openvdb::BBoxd(Vec3R(b.lo.x, b.lo.y, b.lo.z),
                                              Vec3R(b.hi.x, b.hi.y, b.hi.z));
                return;
            }
            const std::string path = cache.vdbPath(frames[i]);
            if (!fileExists(path)) return;                       // another shard's frame
            const VdbFrame f = readCacheVdb(reader, frames[i]);  // verified, a level set
            boxes[i] = subject.kind == Subject::kParts ? partBounds(f, subject.parts, path)
                                                       : worldBounds(*f.surface);
        },
        advance);
    SubjectView view;
    for (const openvdb::BBoxd& b : boxes)
        if (!b.empty()) view.box.expand(b);
    if (view.box.empty())
        throw badInput(lookAt.empty() ? "preview" : "--look-at",
                       subject.what + " is not in the frames asked for");
    view.target = lookAt.find(',') != std::string::npos ? subject.point : view.box.getCenter();
    return view;
}

namespace {

/// Refuses a request that cannot be met, before anything is read. @throw ConfigError.
void checkRequest(const PreviewRequest& request) {
    try {
        checkSettings(request.settings);
    } catch (const std::invalid_argument& e) {
        throw badInput("preview", e.what());
    }
    if (request.turntable < 0 || request.turntable > 100000)
        throw badInput("--turntable", "expected a number of steps in 1..100000");
    if (request.turntable > 0 && request.moviePath.empty())
        throw badInput("--turntable", "a turntable is a movie: give --movie FILE.mp4 or .gif");
    if (request.turntable > 0 && request.sheet)
        throw badInput("--turntable", "a turntable orbits one --frame, not a --sheet");
    if (request.pngPath.empty() && request.moviePath.empty())
        throw badInput("preview", "expected --png FILE.png or --movie FILE.mp4");
    if (!(request.motionBlurFrames >= 0.0 && request.motionBlurFrames <= 4.0))
        throw badInput("--motion-blur", "expected a shutter of 0 to 4 frames");
}

/// The translucent parts of a frame, by its creature grid's labels and the manifest's
/// translucency; null labels where the scene has no translucent part.
TranslucentParts translucentParts(const CacheManifest& m, const VdbFrame& f) {
    TranslucentParts out;
    if (!f.creature || m.translucency.empty()) return out;
    const auto names = f.creature->getMetadata<openvdb::StringMetadata>(kCreatureNamesKey);
    if (!names) return out;
    std::istringstream words(names->value());
    for (std::string name; words >> name;) {
        const auto t = m.translucency.find(name);
        out.byLabel.push_back(t == m.translucency.end() ? Translucency{} : t->second);
    }
    out.labels = f.creature.get();
    return out;
}

/// A frame's picture: with a shutter, the mean (in linear light) of kMotionBlurSamples pictures
/// of its level set advected along its velocities at evenly spaced times through the shutter,
/// centred on the frame.
RgbImage framePicture(const CacheManifest& m, const VdbFrame& f, const PreviewRenderSettings& s,
                      double shutterFrames) {
    const TranslucentParts parts = translucentParts(m, f);
    const TranslucentParts* translucent = parts.labels ? &parts : nullptr;
    if (!(shutterFrames > 0.0) || !f.velocity)
        return renderLevelSet(*f.surface, s, f.color.get(), translucent);
    std::vector<float> sum(size_t(s.width) * size_t(s.height) * 3, 0.0f);
    RgbImage out(s.width, s.height);
    for (int k = 0; k < kMotionBlurSamples; ++k) {
        const double frames = shutterFrames * (double(k) / (kMotionBlurSamples - 1) - 0.5);
        const openvdb::FloatGrid::Ptr moved =
            advectedLevelSet(*f.surface, *f.velocity, frames / m.fps);
        const RgbImage image = renderLevelSet(*moved, s, f.color.get(), translucent);
        for (size_t i = 0; i < sum.size(); ++i) sum[i] += fromSrgbByte(image.pixels[i]);
    }
    for (size_t i = 0; i < sum.size(); ++i)
        out.pixels[i] = toSrgbByte(sum[i] / float(kMotionBlurSamples));
    return out;
}

/// The frames a request pictures: its one --frame, or (a sheet, a movie) those it selects that
/// have a level set. @throw ConfigError.
std::vector<int> requestFrames(const CacheReader& reader, const std::string& dir,
                               const PreviewRequest& request) {
    const CacheManifest& m = reader.manifest();
    const CacheDir& cache = reader.cache();
    const bool several = request.sheet || (!request.moviePath.empty() && request.turntable == 0);
    if (!several) {
        if (!request.frames || request.frames->first != request.frames->last)
            throw badInput("--frame", "expected one frame N (or --sheet or --movie for several)");
        const int f = request.frames->first;
        if (f < m.frameStart || f > m.frameEnd)
            throw badInput("--frame", "frame " + std::to_string(f) + " is outside the cache's " +
                                          std::to_string(m.frameStart) + "-" +
                                          std::to_string(m.frameEnd));
        if (!fileExists(cache.vdbPath(f)))
            throw badInput(cache.vdbPath(f), "no level set for frame " + std::to_string(f) +
                                                 ": run `blobflow levelset` for it first");
        return {f};
    }
    const FrameRange range{m.frameStart, m.frameEnd};
    std::vector<int> frames = framesPresent(
        reader, selectFrames(range, request.frames ? &*request.frames : nullptr, nullptr),
        [&](int f) { return cache.vdbPath(f); }, "level set " + m.name + ".####.vdb",
        request.allowMissing, request.missing);
    if (frames.empty()) throw badInput(dir, "no level sets to preview in the frames asked for");
    return frames;
}

}  // namespace

PreviewResult runPreview(const std::string& dir, const PreviewRequest& request) {
    checkRequest(request);
    const CacheManifest m = readManifest(dir);
    const CacheReader reader(dir, m);
    PreviewResult result;
    result.frames = requestFrames(reader, dir, request);
    const std::vector<int>& frames = result.frames;

    // The subject's box over every frame: one camera for all of them, so the motion shows.
    const SubjectView subject =
        subjectOverFrames(dir, request.lookAt, frames, request.framingProgress);
    result.subjectBox = subject.box;

    PreviewRenderSettings settings = request.settings;
    settings.frameBox = subject.box;
    settings.target = subject.target;
    const int pictures = request.turntable > 0 ? request.turntable : int(frames.size());
    const auto azimuthOf = [&](int i) {
        return request.turntable > 0 ? request.settings.azimuthDegrees + 360.0 * i / pictures
                                     : request.settings.azimuthDegrees;
    };
    if (!settings.distance) {  // one distance for the whole turntable too
        double d = 0.0;
        for (int i = 0; i < (request.turntable > 0 ? pictures : 1); ++i) {
            PreviewRenderSettings turned = settings;
            turned.azimuthDegrees = azimuthOf(i);
            d = std::max(d, framingDistance(result.subjectBox, *settings.target, turned));
        }
        settings.distance = d;
    }
    result.target = *settings.target;
    result.distance = *settings.distance;
    result.pictures = pictures;

    std::optional<MovieWriter> movie;
    if (!request.moviePath.empty())
        movie.emplace(request.moviePath, settings.width, settings.height, m.fps);
    std::optional<VdbFrame> turntableFrame;
    if (request.turntable > 0) turntableFrame = readCacheVdb(reader, frames[0]);
    std::vector<RgbImage> images(static_cast<size_t>(pictures));
    RgbImage first;
    std::vector<RgbImage> tiles;
    inOrderedBatches(
        size_t(pictures),
        [&](size_t i) {
            PreviewRenderSettings s = settings;
            s.azimuthDegrees = azimuthOf(int(i));
            if (turntableFrame) {
                images[i] = framePicture(m, *turntableFrame, s, request.motionBlurFrames);
            } else {
                const VdbFrame f = readCacheVdb(reader, frames[i]);  // verified, a level set
                images[i] = framePicture(m, f, s, request.motionBlurFrames);
            }
        },
        [&](size_t i) {
            if (movie) movie->add(images[i]);
            if (request.sheet)
                tiles.push_back(std::move(images[i]));
            else if (i == 0)
                first = std::move(images[i]);
            images[i] = RgbImage();  // a movie's frames are not all kept
            if (request.progress) request.progress(i + 1, size_t(pictures));
        });
    if (movie) movie->finish();
    if (!request.pngPath.empty())
        writePng(request.pngPath, request.sheet ? contactSheet(tiles) : first);
    return result;
}

}  // namespace blobflow
