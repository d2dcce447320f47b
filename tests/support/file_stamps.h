// Whether the files of a folder were replaced: each file's inode and modification time, which
// an atomic write (a new file renamed over the old) changes, while a kept file keeps both.
#pragma once

#include <sys/stat.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace blobflow::test {

/// Each file of a folder by name: its inode and modification time (ns).
using FileStamps = std::map<std::string, std::pair<uintmax_t, int64_t>>;

inline FileStamps fileStamps(const std::filesystem::path& dir) {
    FileStamps stamps;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
        struct stat st {};
        if (e.is_regular_file() && ::stat(e.path().c_str(), &st) == 0)
            stamps[e.path().filename().string()] = {
                st.st_ino, int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec};
    }
    return stamps;
}

/// The files of `dir` made or replaced since `before`.
inline std::vector<std::string> writtenSince(const std::filesystem::path& dir,
                                             const FileStamps& before) {
    std::vector<std::string> written;
    for (const auto& [name, stamp] : fileStamps(dir))
        if (!before.count(name) || before.at(name) != stamp) written.push_back(name);
    return written;
}

}  // namespace blobflow::test
