// The corpus of broken scene files in tests/bad_scenes/, each run through the real executable as a
// user or a farm runs it: `blobflow run FILE --out DIR` must refuse it with exit code 2, a
// diagnostic line naming the file, the JSON pointer and what was expected, and write nothing.
//
// Every file starts with comment lines that say what it must give (scene files allow comments):
//   // expect: <a substring of the diagnostic's message>
//   // pointer: <the JSON pointer it names; empty when the problem has no pointer, e.g. a syntax
//   error>
//   // line: <the line it names, optional: for syntax errors>
// One test case (one CTest entry) per file: BadScenes/BadScene.Refused/<file stem>.
#include "tests/support/run_blobflow.h"
#include "tests/support/scratch_dir.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace blobflow {
namespace {

namespace fs = std::filesystem;

const fs::path kCorpus = fs::path(BLOBFLOW_SOURCE_DIR) / "tests" / "bad_scenes";

/// What a corpus file says it must give.
struct Expectation {
    std::optional<std::string> message;  ///< `// expect:`
    std::optional<std::string> pointer;  ///< `// pointer:`
    std::optional<int> line;             ///< `// line:`
};

std::string slurp(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

std::string trimmed(const std::string& s) {
    const size_t b = s.find_first_not_of(" \t\r");
    if (b == std::string::npos) return "";
    return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

/// Reads the `// key: value` lines at the top of a corpus file (until the first other line).
Expectation readExpectation(const fs::path& file) {
    Expectation e;
    std::istringstream in(slurp(file));
    std::string line;
    while (std::getline(in, line) && line.rfind("//", 0) == 0) {
        const std::string body = line.substr(2);
        const size_t colon = body.find(':');
        if (colon == std::string::npos) continue;
        const std::string key = trimmed(body.substr(0, colon));
        const std::string value = trimmed(body.substr(colon + 1));
        if (key == "expect" && !e.message)
            e.message = value;
        else if (key == "pointer" && !e.pointer)
            e.pointer = value;
        else if (key == "line" && !e.line)
            e.line = std::atoi(value.c_str());
    }
    return e;
}

/// Every .json file of the corpus, sorted so that the test order is stable.
std::vector<fs::path> corpusFiles() {
    std::vector<fs::path> files;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(kCorpus, ec))
        if (entry.is_regular_file() && entry.path().extension() == ".json")
            files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    return files;
}

using test::Result;

/// Runs `blobflow ARGS` (bounded to 60 s: a hang fails as exit code 124; a crash shows as 128 +
/// the signal number).
Result blobflow(const std::string& args) { return test::blobflow(args, 60); }

/// The first line of text holding every one of the fragments, if any.
std::optional<std::string> lineWithAll(const std::string& text,
                                       const std::vector<std::string>& fragments) {
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
        const bool all = std::all_of(fragments.begin(), fragments.end(), [&](const std::string& f) {
            return line.find(f) != std::string::npos;
        });
        if (all) return line;
    }
    return std::nullopt;
}

class BadScene : public ::testing::TestWithParam<fs::path> {};

TEST_P(BadScene, Refused) {
    const fs::path file = GetParam();
    const Expectation e = readExpectation(file);
    ASSERT_TRUE(e.message && !e.message->empty()) << file << ": no `// expect: MESSAGE` line";
    ASSERT_TRUE(e.pointer) << file << ": no `// pointer: POINTER` line";

    const test::ScratchDir scratch;
    const fs::path out = scratch.path() / "out";
    const Result r = blobflow("run " + file.string() + " --out " + out.string());

    EXPECT_EQ(r.code, 2) << "exit code (2: bad input; 3: internal error; 128 + N: killed by signal "
                            "N; 124: hung)\nstderr:\n"
                         << r.err;
    EXPECT_FALSE(fs::exists(out)) << "output written for a refused scene: " << out;

    // One diagnostic line names the file (with the line where known), the pointer and the message:
    //   FILE[:LINE:COL]: error: POINTER: MESSAGE
    std::vector<std::string> fragments = {
        file.string() + (e.line ? ":" + std::to_string(*e.line) + ":" : ""), *e.message};
    if (!e.pointer->empty()) fragments.push_back(" " + *e.pointer + ": ");
    const auto line = lineWithAll(r.err, fragments);
    EXPECT_TRUE(line) << "no diagnostic line naming all of\n  file:    " << fragments[0]
                      << "\n  message: " << *e.message
                      << "\n  pointer: " << (e.pointer->empty() ? "(none)" : *e.pointer)
                      << "\nstderr:\n"
                      << r.err;
}

/// Test names from file stems: GoogleTest allows letters, digits and underscores only.
std::string caseName(const ::testing::TestParamInfo<fs::path>& info) {
    std::string name = info.param.stem().string();
    for (char& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    return name;
}

INSTANTIATE_TEST_SUITE_P(BadScenes, BadScene, ::testing::ValuesIn(corpusFiles()), caseName);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(BadScene);  // an empty corpus fails below instead

TEST(BadSceneCorpus, IsThereAndEveryFileSaysWhatItMustGive) {
    const std::vector<fs::path> files = corpusFiles();
    EXPECT_GE(files.size(), 20u) << "the corpus " << kCorpus << " is missing or nearly empty";
    std::vector<std::string> names;
    for (const fs::path& f : files) {
        const Expectation e = readExpectation(f);
        EXPECT_TRUE(e.message && !e.message->empty()) << f << ": no `// expect:` line";
        EXPECT_TRUE(e.pointer) << f << ": no `// pointer:` line";
        if (e.pointer && !e.pointer->empty()) {
            EXPECT_EQ(e.pointer->front(), '/') << f << ": a JSON pointer starts with /";
        }
        names.push_back(caseName({f, 0}));
    }
    std::sort(names.begin(), names.end());
    EXPECT_EQ(std::adjacent_find(names.begin(), names.end()), names.end())
        << "two corpus files map to the same test name";
}

}  // namespace
}  // namespace blobflow
