// Frame selection: ranges (--frames A-B) and shards (--shard I/N) of a scene's frames.
#pragma once

#include <string>
#include <vector>

namespace blobflow {

/// Inclusive range of frame numbers.
struct FrameRange {
    int first = 1;
    int last = 1;
};

/// Parses "A-B" or "A". @throw ConfigError (file "--frames") if malformed or B < A.
FrameRange parseFrameRange(const std::string& text);

/// Shard I of N, 1 <= I <= N. Shard I takes every N-th frame, starting at the I-th frame of the
/// selection, so that hard frames that cluster in time spread over the shards.
struct Shard {
    int index = 1;
    int count = 1;
};

/// Parses "I/N". @throw ConfigError (file "--shard") if malformed or out of range.
Shard parseShard(const std::string& text);

/// The frames of [scene range] ∩ [range] that belong to the shard, increasing.
std::vector<int> selectFrames(FrameRange sceneRange, const FrameRange* range, const Shard* shard);

/// "NAME.0001.vdb": 4-digit zero padding (wider when the frame needs it), as Houdini and
/// Blender name sequences.
std::string paddedFrame(int frame);

}  // namespace blobflow
