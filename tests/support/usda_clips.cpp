#include "tests/support/usda_clips.h"

#include <filesystem>
#include <map>
#include <memory>

namespace blobflow::test {
namespace {

namespace fs = std::filesystem;

/// One clip set's metadata, its asset paths resolved.
struct ClipSet {
    std::vector<std::string> clips;  ///< files, by index
    std::string primPath;
    std::vector<std::pair<double, int>> active;    ///< (stage time, clip index)
    std::vector<std::pair<double, double>> times;  ///< (stage time, clip time)
    std::string manifest;                          ///< file; empty when not authored
};

std::string resolve(const fs::path& folder, const std::string& asset) {
    return (folder / asset).lexically_normal().string();
}

std::vector<std::pair<double, double>> pairs(const UsdaValue& value, const std::string& what) {
    std::vector<std::pair<double, double>> out;
    for (const std::vector<double>& p : value.asTupleArray(2)) out.emplace_back(p[0], p[1]);
    if (out.empty()) throw std::runtime_error("clips: " + what + " is empty");
    return out;
}

ClipSet readClipSet(const UsdaValue& set, const fs::path& folder) {
    const auto need = [&](const char* key) -> const UsdaValue& {
        const UsdaValue* v = set.find(key);
        if (!v) throw std::runtime_error(std::string("clips: no ") + key);
        return *v;
    };
    ClipSet c;
    for (const UsdaValue& a : need("assetPaths").asArray())
        c.clips.push_back(resolve(folder, a.asAssetPath()));
    c.primPath = need("primPath").asString();
    for (const auto& [t, index] : pairs(need("active"), "active")) {
        if (index < 0 || index >= double(c.clips.size()) || index != int(index))
            throw std::runtime_error("clips: active names clip " + std::to_string(index) + " of " +
                                     std::to_string(c.clips.size()));
        c.active.emplace_back(t, int(index));
    }
    c.times = pairs(need("times"), "times");
    if (const UsdaValue* m = set.find("manifestAssetPath"))
        c.manifest = resolve(folder, m->asAssetPath());
    return c;
}

/// The clip time of a stage time: `times` is piecewise linear, held beyond its ends.
double clipTime(const ClipSet& c, double t) {
    if (t <= c.times.front().first) return c.times.front().second;
    for (size_t i = 1; i < c.times.size(); ++i)
        if (t <= c.times[i].first) {
            const auto [t0, c0] = c.times[i - 1];
            const auto [t1, c1] = c.times[i];
            return t1 == t0 ? c1 : c0 + (c1 - c0) * (t - t0) / (t1 - t0);
        }
    return c.times.back().second;
}

/// The clip active at a stage time: the last entry at or before it, the first before them all.
int activeClip(const ClipSet& c, double t) {
    int index = c.active.front().second;
    for (const auto& [time, i] : c.active)
        if (time <= t) index = i;
    return index;
}

/// A time sample at t: exact, else held from the nearest sample before (the first before all).
UsdaValue sampleAt(const UsdaAttribute& a, double t) {
    if (a.timeSamples.empty()) return a.defaultValue ? *a.defaultValue : UsdaValue{};
    auto it = a.timeSamples.upper_bound(t);
    if (it == a.timeSamples.begin()) return it->second;
    return std::prev(it)->second;
}

class Composer {
public:
    const UsdaLayer& layer(const std::string& file) {
        std::unique_ptr<UsdaLayer>& l = mLayers[file];
        if (!l) l = std::make_unique<UsdaLayer>(parseUsdaFile(file));
        return *l;
    }

    /// Fills the attributes of prim (path `path` in the stage) and its descendants from the set.
    void fill(UsdaPrim& prim, const std::string& anchor, const ClipSet& set) {
        const std::string clipPrim = set.primPath + prim.path.substr(anchor.size());
        const UsdaPrim* declared =
            set.manifest.empty() ? nullptr : layer(set.manifest).findPrim(clipPrim);
        for (UsdaAttribute& a : prim.attributes) {
            if (a.isUniform() || a.defaultValue || !a.timeSamples.empty()) continue;  // stronger
            if (!set.manifest.empty() && !(declared && declared->findAttribute(a.name))) continue;
            for (const auto& [stageTime, unused] : set.times) {
                const UsdaPrim* source =
                    layer(set.clips[size_t(activeClip(set, stageTime))]).findPrim(clipPrim);
                const UsdaAttribute* sampled = source ? source->findAttribute(a.name) : nullptr;
                UsdaValue none;
                none.text = "None";
                a.timeSamples[stageTime] = sampled && !sampled->timeSamples.empty()
                                               ? sampleAt(*sampled, clipTime(set, stageTime))
                                               : none;
            }
        }
        for (UsdaPrim& child : prim.children) fill(child, anchor, set);
    }

    void compose(UsdaPrim& prim, const fs::path& folder) {
        const auto clips = prim.metadata.find("clips");
        if (clips != prim.metadata.end())
            for (const UsdaValue& set : clips->second.elements)
                fill(prim, prim.path, readClipSet(set, folder));
        for (UsdaPrim& child : prim.children) compose(child, folder);
    }

private:
    std::map<std::string, std::unique_ptr<UsdaLayer>> mLayers;
};

}  // namespace

UsdaLayer readUsdStage(const std::string& path) {
    UsdaLayer top = parseUsdaFile(path);
    Composer composer;
    const fs::path folder = fs::path(path).parent_path();
    for (UsdaPrim& prim : top.rootPrims) composer.compose(prim, folder);
    return top;
}

}  // namespace blobflow::test
