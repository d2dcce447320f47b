#include "pipeline/run/frames.h"

#include "core/config_error.h"

#include <cstdio>
#include <regex>

namespace blobflow {

namespace {

[[noreturn]] void fail(const std::string& option, const std::string& message) {
    Diagnostic d;
    d.file = option;
    d.message = message;
    throw ConfigError({d});
}

}  // namespace

FrameRange parseFrameRange(const std::string& text) {
    static const std::regex re(R"(^\s*(-?\d+)\s*(?:-\s*(-?\d+)\s*)?$)");
    std::smatch m;
    if (!std::regex_match(text, m, re))
        fail("--frames", "expected A-B or A (frame numbers), got \"" + text + "\"");
    FrameRange r;
    r.first = std::stoi(m[1]);
    r.last = m[2].matched ? std::stoi(m[2]) : r.first;
    if (r.last < r.first)
        fail("--frames", "expected the last frame >= the first, got \"" + text + "\"");
    return r;
}

Shard parseShard(const std::string& text) {
    static const std::regex re(R"(^\s*(\d+)\s*/\s*(\d+)\s*$)");
    std::smatch m;
    if (!std::regex_match(text, m, re)) fail("--shard", "expected I/N, got \"" + text + "\"");
    Shard s;
    s.index = std::stoi(m[1]);
    s.count = std::stoi(m[2]);
    if (s.count < 1 || s.index < 1 || s.index > s.count)
        fail("--shard", "expected 1 <= I <= N in I/N, got \"" + text + "\"");
    return s;
}

std::vector<int> selectFrames(FrameRange scene, const FrameRange* range, const Shard* shard) {
    int first = scene.first, last = scene.last;
    if (range) {
        first = std::max(first, range->first);
        last = std::min(last, range->last);
    }
    std::vector<int> frames;
    for (int f = first, i = 0; f <= last; ++f, ++i)
        if (!shard || i % shard->count == shard->index - 1) frames.push_back(f);
    return frames;
}

std::string paddedFrame(int frame) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%04d", frame);
    return buf;
}

}  // namespace blobflow
