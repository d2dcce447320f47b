// Movies of preview pictures: RGB frames piped to Debian's ffmpeg executable, which encodes
// H.264 in an MP4 (.mp4) or a looping palette GIF (.gif). Written atomically: a temporary file
// beside the target, renamed when ffmpeg has finished without error.
#pragma once

#include <cstdio>
#include <string>

#include "exporters/pictures/png.h"

namespace blobflow {

/// Name of the encoder executable, found on PATH ("ffmpeg"); BLOBFLOW_FFMPEG overrides it.
std::string movieEncoderCommand();

/// A movie being written, one frame at a time, all of one size.
class MovieWriter {
public:
    /// Starts the encoder for `path` (.mp4 or .gif), `width` x `height` pixels (an MP4's odd
    /// width or height gets one black column or row more: H.264's 4:2:0 needs even sizes), at
    /// `fps` frames a second (> 0). Ignores SIGPIPE from then on, so that an encoder that dies
    /// is an IoError rather than the end of the process.
    /// @throw std::invalid_argument for another extension or fps <= 0; IoError if the encoder
    ///        cannot be started.
    MovieWriter(std::string path, int width, int height, double fps);
    /// Without finish(): stops the encoder and leaves the target as it was.
    ~MovieWriter();
    MovieWriter(const MovieWriter&) = delete;
    MovieWriter& operator=(const MovieWriter&) = delete;

    /// @throw std::invalid_argument for an image of another size; IoError if the encoder died.
    void add(const RgbImage& frame);
    /// Waits for the encoder and renames the movie into place.
    /// @throw IoError naming the encoder's message when it failed.
    void finish();
    int framesAdded() const { return mFrames; }

private:
    void stop();

    std::string mPath, mTemp, mLog;
    int mWidth, mHeight;
    int mFrames = 0;
    FILE* mPipe = nullptr;
};

}  // namespace blobflow
