// The command line's parts, shared by its files: the exit codes, the options every stage command
// shares, and one function per group of subcommands that adds them to the app and says what each
// does once chosen.
#pragma once

#include "pipeline/run/frames.h"
#include "pipeline/run/progress.h"
#include "pipeline/run/run.h"
#include "pipeline/run/stages.h"
#include "pipeline/run/verify.h"

#include <CLI/CLI.hpp>

#include <functional>
#include <iostream>
#include <string>
#include <vector>

namespace blobflow::cli {

constexpr int kExitOk = 0;
constexpr int kExitCheckFailed = 1;
constexpr int kExitBadInput = 2;
constexpr int kExitInternal = 3;

/// An output file option must name a file with this extension ("x.svg", not ".svg" or "x.sv").
void requireFileExtension(const std::string& option, const std::string& file,
                          const std::string& extension);

/// Frames without a surface are said on stderr, never silently (also with --quiet).
void warnEmptyFrames(const char* command, const std::vector<FrameCheck>& checks);

/// Options every stage command shares.
struct CommonOptions {
    std::string frames;
    std::string shard;
    bool progress = false;
    bool quiet = false;
    int threads = 0;
    bool allowMissing = false;
    std::vector<int> missing;  ///< the frames left out with --allow-missing
    /// Files their frames' records list that are gone, gone on without with --allow-missing.
    std::vector<std::string> missingFiles;
    /// Stale temporary files of killed runs that the stage removed from its folder.
    std::vector<std::string> removedTemporaries;

    /// The stages that read a cache folder refuse a hole in the shot unless told to go on.
    void addAllowMissing(CLI::App* cmd) {
        cmd->add_flag("--allow-missing", allowMissing,
                      "go on without the frames that lack their files (named on stderr)");
    }

    /// Names the frames left out with --allow-missing, and the files the others went on without
    /// (also with --quiet).
    void warnMissing(const char* command) const {
        if (!missing.empty())
            std::cerr << "blobflow " << command << ": warning: frame"
                      << (missing.size() > 1 ? "s " : " ") << frameList(missing)
                      << (missing.size() > 1 ? " are" : " is")
                      << " missing; left out (--allow-missing)\n";
        for (const std::string& file : missingFiles)
            std::cerr << "blobflow " << command << ": warning: " << file
                      << " is missing, though its frame's record lists it; the frame goes on "
                         "without it (--allow-missing)\n";
    }

    /// Says how many stale temporary files the stage removed (also with --quiet: a folder's
    /// files changed).
    void sayRemovedTemporaries(const char* command) const {
        if (removedTemporaries.empty()) return;
        const size_t n = removedTemporaries.size();
        std::cerr << "blobflow " << command << ": removed " << n << " temporary file"
                  << (n > 1 ? "s" : "") << " left by a blobflow process that no longer runs ("
                  << removedTemporaries.front() << (n > 1 ? ", ..." : "") << ")\n";
    }

    void addTo(CLI::App* cmd, bool withShard) {
        cmd->add_option("--frames", frames,
                        "frame range A-B (or one frame A) of the scene's range");
        if (withShard)
            cmd->add_option("--shard", shard,
                            "shard I/N: every N-th frame from the I-th (1 <= I <= N), for farms");
        cmd->add_option("--threads", threads, "worker threads (default: all cores)")
            ->check(CLI::NonNegativeNumber);
        addProgressAndQuiet(cmd);
    }

    /// --progress and --quiet, of every command that shows progress and a summary.
    void addProgressAndQuiet(CLI::App* cmd) {
        cmd->add_flag("--progress", progress, "show progress even when stderr is not a terminal");
        cmd->add_flag("--quiet", quiet, "no progress and no summary");
    }

    /// The options every stage runner takes, from these; the stage's own are added by its
    /// command.
    void fill(StageCommon& o, Progress& p) {
        if (!frames.empty()) o.frames = parseFrameRange(frames);
        if (!shard.empty()) o.shard = parseShard(shard);
        o.progress = &p;
        o.removedTemporaries = &removedTemporaries;
        o.warn = [](const std::string& line) { std::cerr << line << "\n"; };  // also with --quiet
    }
    /// The same for a stage over a cache folder, with --allow-missing.
    void fill(CacheStageCommon& o, Progress& p) {
        fill(static_cast<StageCommon&>(o), p);
        o.allowMissing = allowMissing;
        o.missing = &missing;  // filled by the stage, named by warnMissing
        o.missingFiles = &missingFiles;
    }

    bool showProgress() const { return !quiet && (progress || stderrIsTerminal()); }
};

/// A subcommand added to the app, and what it does when it is the one chosen: its exit code.
/// The progress shown is made after parsing, from the common options.
struct Command {
    CLI::App* app;
    std::function<int(Progress& progress)> run;
};

/// run, levelset, mesh, subdivide, export and check (stage_commands.cpp).
std::vector<Command> addStageCommands(CLI::App& app, CommonOptions& common);
/// tracks, bench, preview and view (tool_commands.cpp).
std::vector<Command> addToolCommands(CLI::App& app, CommonOptions& common);
/// nodes (nodes_command.cpp).
Command addNodesCommand(CLI::App& app);

/// What `blobflow --version` prints (version.cpp): the version, the git commit of the build
/// ("unknown" outside a git checkout) and, a line each, the libraries it was built against
/// with their versions; no newline at the end.
std::string versionText();

}  // namespace blobflow::cli
