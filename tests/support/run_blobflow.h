// Runs the blobflow executable as a user would, from a shell, for end-to-end tests.
#pragma once

#include "core/atomic_file.h"
#include "tests/support/scratch_dir.h"

#include <sys/wait.h>

#include <cstdlib>
#include <string>

namespace blobflow::test {

/// What one command did.
struct Result {
    int code = -1;  ///< exit code; 128 + the signal number when killed (139: SIGSEGV)
    std::string out, err;
};

/// Runs `EXE ARGS` in a shell, capturing stdout, stderr and the exit code. With a time limit
/// (seconds), a hang fails as exit code 124. `shell` runs first in the same shell (e.g.
/// `ulimit -v N;`).
inline Result runExecutable(const std::string& exe, const std::string& args,
                            int timeLimitSeconds = 0, const std::string& shell = "") {
    const ScratchDir tmp("capture");
    const std::string out = tmp / "stdout.txt";
    const std::string err = tmp / "stderr.txt";
    const std::string limit =
        timeLimitSeconds > 0 ? "timeout -k 5 " + std::to_string(timeLimitSeconds) + " " : "";
    const std::string cmd = shell + limit + exe + " " + args + " >" + out + " 2>" + err;
    const int status = std::system(cmd.c_str());
    Result r;
    r.code = WIFEXITED(status)     ? WEXITSTATUS(status)
             : WIFSIGNALED(status) ? 128 + WTERMSIG(status)
                                   : -1;
    r.out = readFile(out);
    r.err = readFile(err);
    return r;
}

/// Runs `blobflow ARGS`: the executable of this build, as runExecutable does.
inline Result blobflow(const std::string& args, int timeLimitSeconds = 0,
                       const std::string& shell = "") {
    return runExecutable(BLOBFLOW_EXE, args, timeLimitSeconds, shell);
}

}  // namespace blobflow::test
