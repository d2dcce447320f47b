#include "exporters/atomic_file.h"

#include "exporters/io_error.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

namespace blobflow {

namespace {

/// host.pid: farm tasks on several machines may share a folder, and pids repeat across hosts.
std::string uniqueSuffix() {
    char host[256] = {0};
    if (::gethostname(host, sizeof host - 1) != 0 || host[0] == 0) std::snprintf(host, sizeof host, "host");
    for (char* c = host; *c; ++c)
        if (*c == '/' || *c == ' ') *c = '_';
    return std::string(host) + "." + std::to_string(::getpid());
}

}  // namespace

AtomicFile::AtomicFile(std::string targetPath)
    : mTarget(std::move(targetPath)), mTemp(mTarget + ".tmp." + uniqueSuffix()) {}

AtomicFile::~AtomicFile() {
    if (!mCommitted) std::remove(mTemp.c_str());
}

void AtomicFile::commit() {
    // fsync so that a crash after the rename cannot leave a renamed but empty file.
    const int fd = ::open(mTemp.c_str(), O_RDONLY);
    if (fd < 0) throw IoError(mTemp + ": cannot open for sync: " + std::strerror(errno));
    const int syncResult = ::fsync(fd);
    ::close(fd);
    if (syncResult != 0) throw IoError(mTemp + ": cannot sync: " + std::strerror(errno));
    if (std::rename(mTemp.c_str(), mTarget.c_str()) != 0)
        throw IoError(mTarget + ": cannot rename temporary file into place: " +
                      std::strerror(errno));
    mCommitted = true;
}

void writeFileAtomically(const std::string& path, const std::string& bytes) {
    AtomicFile file(path);
    {
        std::ofstream out(file.tempPath(), std::ios::binary | std::ios::trunc);
        if (!out) throw IoError(path + ": cannot open for writing: " + std::strerror(errno));
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        out.flush();
        if (!out) throw IoError(path + ": write failed (disk full?)");
    }
    file.commit();
}

std::string readFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(path + ": cannot open for reading: " + std::strerror(errno));
    std::ostringstream s;
    s << in.rdbuf();
    if (in.bad()) throw IoError(path + ": read failed");
    return s.str();
}

}  // namespace blobflow
