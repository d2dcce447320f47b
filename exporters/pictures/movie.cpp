#include "exporters/pictures/movie.h"

#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/io_error.h"

namespace blobflow {

namespace {

/// The path as one word for /bin/sh: in single quotes, with each ' closed, escaped and reopened.
std::string shellQuoted(const std::string& s) {
    std::string out = "'";
    for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

bool endsWith(const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() &&
           s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string readWhole(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream text;
    text << in.rdbuf();
    std::string s = text.str();
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
    return s;
}

}  // namespace

std::string movieEncoderCommand() {
    const char* env = std::getenv("BLOBFLOW_FFMPEG");
    return env && *env ? env : "ffmpeg";
}

MovieWriter::MovieWriter(std::string path, int width, int height, double fps)
    : mPath(std::move(path)), mWidth(width), mHeight(height) {
    const bool gif = endsWith(mPath, ".gif");
    if (!gif && !endsWith(mPath, ".mp4"))
        throw std::invalid_argument("movie: " + mPath + ": expected a .mp4 or .gif file");
    if (!(fps > 0.0)) throw std::invalid_argument("movie: the frame rate must be > 0");
    if (width < 1 || height < 1) throw std::invalid_argument("movie: empty frames");
    const std::string suffix = ".tmp." + std::to_string(getpid());
    mTemp = mPath + suffix;
    mLog = mPath + suffix + ".log";
    std::ostringstream rate;
    rate.precision(17);
    rate << fps;
    std::string encode;
    if (gif)  // one palette for the whole movie, made from all its frames
        encode =
            "-filter_complex 'split[a][b];[a]palettegen=stats_mode=full[p];[b][p]paletteuse' "
            "-loop 0 -f gif";
    else
        encode =
            "-vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' -c:v libx264 -preset medium -crf 18 "
            "-pix_fmt yuv420p -movflags +faststart -f mp4";
    const std::string command = movieEncoderCommand() +
                                " -hide_banner -loglevel error -nostdin -y -f rawvideo "
                                "-pix_fmt rgb24 -s " +
                                std::to_string(width) + "x" + std::to_string(height) +
                                " -framerate " + rate.str() + " -i - " + encode + " " +
                                shellQuoted(mTemp) + " 2> " + shellQuoted(mLog);
    std::signal(SIGPIPE, SIG_IGN);  // a dead encoder is an error of fwrite, not a signal
    mPipe = popen(command.c_str(), "w");
    if (!mPipe) throw IoError("movie: cannot start " + movieEncoderCommand());
}

MovieWriter::~MovieWriter() {
    if (mPipe) {
        pclose(mPipe);
        mPipe = nullptr;
    }
    std::remove(mTemp.c_str());
    std::remove(mLog.c_str());
}

void MovieWriter::add(const RgbImage& frame) {
    if (frame.width != mWidth || frame.height != mHeight ||
        frame.pixels.size() != size_t(mWidth) * size_t(mHeight) * 3)
        throw std::invalid_argument("movie: a frame of another size");
    if (!mPipe) throw IoError(mPath + ": the movie is finished");
    if (std::fwrite(frame.pixels.data(), 1, frame.pixels.size(), mPipe) != frame.pixels.size())
        throw IoError(mPath + ": the encoder stopped: " + readWhole(mLog));
    ++mFrames;
}

void MovieWriter::finish() {
    if (!mPipe) throw IoError(mPath + ": the movie is finished");
    const int status = pclose(mPipe);
    mPipe = nullptr;
    if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        const std::string log = readWhole(mLog);
        const bool missing = WIFEXITED(status) && WEXITSTATUS(status) == 127;
        throw IoError(mPath + ": " +
                      (missing ? movieEncoderCommand() +
                                     " not found (install Debian's ffmpeg: apt-get install ffmpeg)"
                               : "the encoder failed: " + log));
    }
    if (mFrames == 0) throw IoError(mPath + ": a movie without frames");
    if (std::rename(mTemp.c_str(), mPath.c_str()) != 0)
        throw IoError(mPath + ": cannot rename " + mTemp + " into place");
}

}  // namespace blobflow
