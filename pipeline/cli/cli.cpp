// blobflow: the command line. The only code that prints results and chooses exit codes:
//   0 success, 1 a `check` expectation failed, 2 bad input or usage, 3 internal or I/O failure.
// Each group of subcommands is in its own file (commands.h); this one parses and dispatches.
#include "core/config_error.h"
#include "core/io_error.h"
#include "core/value_error.h"
#include "pipeline/cli/commands.h"

#include <tbb/global_control.h>
#include <CLI/CLI.hpp>

#include <csignal>
#include <cstdio>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <filesystem>
#include <iostream>
#include <memory>

namespace blobflow::cli {

/// An output file option must name a file with this extension ("x.svg", not ".svg" or "x.sv").
void requireFileExtension(const std::string& option, const std::string& file,
                          const std::string& extension) {
    const std::filesystem::path p(file);
    if (p.extension() == extension && !p.stem().empty()) return;
    Diagnostic d;
    d.file = option;
    d.message = "expected a file name ending in " + extension + ", got \"" + file + "\"";
    throw ConfigError({d});
}

/// Frames without a surface are said on stderr, never silently (also with --quiet).
void warnEmptyFrames(const char* command, const std::vector<FrameCheck>& checks) {
    for (const FrameCheck& c : checks)
        if (c.empty()) std::cerr << emptyFrameWarning(command, c.frame) << "\n";
}

namespace {

int runCli(int argc, char** argv) {
    CLI::App app{
        "blobflow: animated BlobTree scenes to OpenVDB level sets, meshes, glTF and USD.\n"
        "Exit codes: 0 success, 1 a check expectation failed, 2 bad input or usage, "
        "3 internal or I/O failure."};
    app.require_subcommand(1);
    app.set_version_flag("--version", versionText(),
                         "the version, the commit and the libraries' versions");

    CommonOptions common;
    std::vector<Command> commands = addStageCommands(app, common);
    for (Command& c : addToolCommands(app, common)) commands.push_back(std::move(c));
    commands.push_back(addNodesCommand(app));

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? kExitOk : kExitBadInput;
    }

    std::unique_ptr<tbb::global_control> threads;
    if (common.threads > 0)
        threads = std::make_unique<tbb::global_control>(
            tbb::global_control::max_allowed_parallelism, static_cast<size_t>(common.threads));
    Progress progress(common.showProgress());
    for (const Command& c : commands)
        if (*c.app) return c.run(progress);
    return kExitOk;
}

}  // namespace
}  // namespace blobflow::cli

using namespace blobflow;
using namespace blobflow::cli;

int main(int argc, char** argv) {
    // A file-size limit (a quota, `ulimit -f`) must fail the write as an I/O error with a message,
    // not kill the process with SIGXFSZ halfway through a frame.
    std::signal(SIGXFSZ, SIG_IGN);
#if defined(__GLIBC__)
    // Every frame allocates and frees the same large buffers (grids, meshes, file text): keep
    // freed memory for the next frame instead of handing it back to the kernel, whose page
    // faults on touching it again cost about a tenth of a final frame's CPU. A fixed mmap
    // threshold keeps buffers below 32 MiB in the heap from the first frame on.
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
    try {
        return runCli(argc, argv);
    } catch (const ConfigError& e) {
        std::cerr << e.what() << "\n";
        return kExitBadInput;
    } catch (const CacheFileError& e) {  // a damaged or foreign file in a cache folder
        std::cerr << "blobflow: error: " << e.what() << "\n";
        return kExitBadInput;
    } catch (const DataError& e) {
        std::cerr << "blobflow: error: " << e.what() << "\n";
        return kExitBadInput;
    } catch (const IoError& e) {
        std::cerr << "blobflow: I/O error: " << e.what() << "\n";
        return kExitInternal;
    } catch (const std::exception& e) {
        std::cerr << "blobflow: internal error: " << e.what() << "\n";
        return kExitInternal;
    }
}
