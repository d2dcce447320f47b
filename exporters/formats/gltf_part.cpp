#include "exporters/formats/gltf_part.h"

#include "core/atomic_file.h"
#include "core/io_error.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace blobflow {
namespace {

using Json = nlohmann::json;

// Version 2: a frame's primitives, one a part (version 1 had one primitive).
constexpr char kMagic[8] = {'B', 'F', 'G', 'L', 'B', 'P', 'T', '2'};
constexpr size_t kHeader = sizeof(kMagic) + sizeof(uint64_t);

Json namedIndices(const std::vector<std::pair<std::string, int>>& named) {
    Json out = Json::array();
    for (const auto& [name, index] : named) out.push_back({name, index});
    return out;
}

Json describe(const GltfEncodedFrame& f) {
    Json views = Json::array();
    for (const GltfEncodedFrame::View& v : f.views) views.push_back({v.target, v.bytes.size()});
    Json accessors = Json::array();
    for (const GltfEncodedFrame::Accessor& a : f.accessors)
        accessors.push_back({{"componentType", a.componentType},
                             {"type", a.type},
                             {"count", a.count},
                             {"view", a.view},
                             {"min", a.min},
                             {"max", a.max}});
    Json primitives = Json::array();
    for (const GltfEncodedFrame::Primitive& p : f.primitives)
        primitives.push_back(
            {{"attributes", namedIndices(p.attributes)},
             {"indices", p.indices},
             {"dracoView", p.dracoView},
             {"dracoIds", namedIndices(p.dracoIds)},
             {"material", p.material},
             {"roughness",
              {{"has", p.hasRoughness}, {"sum", p.roughnessSum}, {"count", p.roughnessCount}}}});
    return {{"frame", f.frame}, {"time", f.timeSeconds},  {"empty", f.empty},
            {"views", views},   {"accessors", accessors}, {"primitives", primitives}};
}

}  // namespace

std::string writeGltfPart(const std::string& path, const GltfEncodedFrame& frame,
                          openvdb::util::NullInterrupter* interrupter, FileSync sync) {
    const std::string json = describe(frame).dump();
    unsigned char length[sizeof(uint64_t)];
    for (size_t i = 0; i < sizeof(length); ++i)
        length[i] = (uint64_t(json.size()) >> (8 * i)) & 0xff;
    AtomicWriter out(path, interrupter, sync);
    out.write(kMagic, sizeof(kMagic));
    out.write(length, sizeof(length));
    out.write(json);
    for (const GltfEncodedFrame::View& v : frame.views) out.write(v.bytes.data(), v.bytes.size());
    return out.commit();
}

namespace {

CacheFileError badPart(const std::string& path, const std::string& what) {
    return CacheFileError(path + ": not a whole glTF part: " + what);
}

/// The part's views, from `start` (after its description): their lengths checked against the
/// bytes left first, before any view is allocated.
std::vector<GltfEncodedFrame::View> readPartViews(const Json& j, const std::string& bytes,
                                                  size_t start, const std::string& path) {
    size_t offset = start;
    const Json& views = j.at("views");
    if (!views.is_array() || views.size() > bytes.size())
        throw badPart(path, "views is not a short list");
    for (const Json& v : views) {
        const uint64_t n = v.at(1).get<uint64_t>();
        if (!v.at(1).is_number_unsigned() || n > bytes.size() - offset)
            throw badPart(path, "a view runs past the end of the file");
        offset += n;
    }
    if (offset != bytes.size()) throw badPart(path, "bytes after its last view");
    offset = start;
    std::vector<GltfEncodedFrame::View> out;
    for (const Json& v : views) {
        GltfEncodedFrame::View view;
        view.target = v.at(0).get<int>();
        const size_t n = v.at(1).get<size_t>();
        view.bytes.assign(bytes.begin() + offset, bytes.begin() + offset + n);
        offset += n;
        out.push_back(std::move(view));
    }
    return out;
}

/// The part's accessors, each on one of its `viewCount` views (or none), with short bounds.
std::vector<GltfEncodedFrame::Accessor> readPartAccessors(const Json& j, size_t fileSize,
                                                          int viewCount, const std::string& path) {
    const Json& accessors = j.at("accessors");
    if (!accessors.is_array() || accessors.size() > fileSize)
        throw badPart(path, "accessors is not a short list");
    std::vector<GltfEncodedFrame::Accessor> out;
    for (const Json& a : accessors) {
        GltfEncodedFrame::Accessor acc;
        acc.componentType = a.at("componentType").get<int>();
        acc.type = a.at("type").get<int>();
        if (!a.at("count").is_number_unsigned())
            throw badPart(path, "an accessor's count is not a count");
        acc.count = a.at("count").get<size_t>();
        acc.view = a.at("view").get<int>();
        if (acc.view < -1 || acc.view >= viewCount)
            throw badPart(path, "an accessor's view is not one of its views");
        for (const char* bound : {"min", "max"}) {
            const Json& values = a.at(bound);
            if (!values.is_array() || values.size() > 16)
                throw badPart(path, "an accessor's bound is not a short list");
            for (const Json& x : values)
                (bound[1] == 'i' ? acc.min : acc.max).push_back(x.get<double>());
        }
        out.push_back(std::move(acc));
    }
    return out;
}

}  // namespace

GltfEncodedFrame parseGltfPart(const std::string& bytes, const std::string& path) {
    const auto bad = [&](const std::string& what) { return badPart(path, what); };
    if (bytes.size() < kHeader || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0)
        throw bad("no BFGLBPT1 header");
    uint64_t length = 0;
    for (size_t i = 0; i < sizeof(uint64_t); ++i)
        length |= uint64_t(static_cast<unsigned char>(bytes[sizeof(kMagic) + i])) << (8 * i);
    if (length > bytes.size() - kHeader) throw bad("its description runs past the end");
    GltfEncodedFrame f;
    try {
        const Json j = Json::parse(bytes.begin() + kHeader, bytes.begin() + kHeader + length);
        f.frame = j.at("frame").get<int>();
        f.timeSeconds = j.at("time").get<double>();
        f.empty = j.at("empty").get<bool>();
        f.views = readPartViews(j, bytes, kHeader + length, path);
        const int viewCount = static_cast<int>(f.views.size());
        f.accessors = readPartAccessors(j, bytes.size(), viewCount, path);
        const int accessorCount = static_cast<int>(f.accessors.size());
        if (!std::isfinite(f.timeSeconds)) throw bad("a time that is not a finite number");
        const Json& primitives = j.at("primitives");
        if (!primitives.is_array() || primitives.size() > 1024)
            throw bad("primitives is not a short list");
        if (!f.empty && primitives.empty()) throw bad("a frame with faces has no primitives");
        for (const Json& pj : primitives) {
            GltfEncodedFrame::Primitive p;
            const auto named = [&](const char* key, int limit,
                                   std::vector<std::pair<std::string, int>>& out) {
                const Json& list = pj.at(key);
                if (!list.is_array() || list.size() > 16)
                    throw bad(std::string(key) + " is not a short list");
                for (const Json& e : list) {
                    const int index = e.at(1).get<int>();
                    if (index < 0 || index >= limit)
                        throw bad(std::string(key) + ": " + std::to_string(index) +
                                  " is out of range");
                    out.emplace_back(e.at(0).get<std::string>(), index);
                }
            };
            named("attributes", accessorCount, p.attributes);
            named("dracoIds", std::numeric_limits<int>::max(), p.dracoIds);
            p.indices = pj.at("indices").get<int>();
            p.dracoView = pj.at("dracoView").get<int>();
            p.material = pj.at("material").get<int>();
            if (p.indices < 0 || p.indices >= accessorCount)
                throw bad("indices is not one of its accessors");
            if (p.dracoView < -1 || p.dracoView >= viewCount)
                throw bad("dracoView is not one of its views");
            if (p.material < 0) throw bad("a material that is not an index");
            const Json& r = pj.at("roughness");
            p.hasRoughness = r.at("has").get<bool>();
            p.roughnessSum = r.at("sum").get<double>();
            if (!r.at("count").is_number_unsigned())
                throw bad("the roughness count is not a count");
            p.roughnessCount = r.at("count").get<size_t>();
            if (!std::isfinite(p.roughnessSum)) throw bad("a sum that is not a finite number");
            f.primitives.push_back(std::move(p));
        }
    } catch (const nlohmann::json::exception& e) {
        throw bad(std::string("its description: ") + e.what());
    }
    return f;
}

}  // namespace blobflow
