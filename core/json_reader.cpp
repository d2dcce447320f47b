#include "core/json_reader.h"

#include "core/field.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <memory>
#include <unordered_map>

namespace blobflow {

std::string describeJsonType(const Json& v) {
    switch (v.type()) {
        case Json::value_t::null:
            return "null";
        case Json::value_t::boolean:
            return v.get<bool>() ? "true" : "false";
        case Json::value_t::string:
            return "the string " + v.dump();
        case Json::value_t::array:
            return "an array";
        case Json::value_t::object:
            return "an object";
        case Json::value_t::number_integer:
        case Json::value_t::number_unsigned:
        case Json::value_t::number_float:
            return v.dump();
        default:
            return "a binary value";
    }
}

std::string describeNumber(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

std::string jsonPointerEscape(const std::string& key) {
    std::string r;
    for (char c : key) {
        if (c == '~')
            r += "~0";
        else if (c == '/')
            r += "~1";
        else
            r += c;
    }
    return r;
}

JsonObjectReader::JsonObjectReader(const Json& object, std::string pointer, DiagnosticSink& sink)
    : mObject(object), mPointer(std::move(pointer)), mSink(sink), mIsObject(object.is_object()) {
    if (!mIsObject)
        mSink.error(mPointer.empty() ? "/" : mPointer,
                    "expected an object, got " + describeJsonType(object));
}

bool JsonObjectReader::has(const std::string& key) const {
    return mIsObject && mObject.contains(key);
}

std::string JsonObjectReader::pointerOf(const std::string& key) const {
    return mPointer + "/" + jsonPointerEscape(key);
}

const Json* JsonObjectReader::get(const std::string& key) { return lookup(key, false); }

const Json* JsonObjectReader::lookup(const std::string& key, bool required) {
    if (!mIsObject) return nullptr;
    auto it = mObject.find(key);
    if (it == mObject.end()) {
        if (required) mSink.error(pointerOf(key), "required field is missing");
        return nullptr;
    }
    mUsed.insert(key);
    return &*it;
}

std::optional<std::string> JsonObjectReader::string(const std::string& key, bool required) {
    const Json* v = lookup(key, required);
    if (!v) return std::nullopt;
    if (!v->is_string()) {
        mSink.error(pointerOf(key), "expected a string, got " + describeJsonType(*v));
        return std::nullopt;
    }
    return v->get<std::string>();
}

std::optional<std::string> JsonObjectReader::oneOf(const std::string& key, bool required,
                                                   const std::string& a, const std::string& b) {
    std::optional<std::string> v = string(key, required);
    if (!v || *v == a || *v == b) return v;
    mSink.error(pointerOf(key), "expected \"" + a + "\" or \"" + b + "\", got \"" + *v + "\"");
    return std::nullopt;
}

std::optional<double> JsonObjectReader::number(const std::string& key, bool required,
                                               std::optional<double> exclusiveMin,
                                               std::optional<double> inclusiveMax) {
    return number(key, required, NumberRange{exclusiveMin, std::nullopt, inclusiveMax, false});
}

std::optional<double> JsonObjectReader::number(const std::string& key, bool required,
                                               const NumberRange& range) {
    const Json* v = lookup(key, required);
    if (!v) return std::nullopt;
    if (!v->is_number()) {
        mSink.error(pointerOf(key), "expected a number, got " + describeJsonType(*v));
        return std::nullopt;
    }
    const double d = v->get<double>();
    if (!std::isfinite(d)) {
        mSink.error(pointerOf(key), "expected a finite number, got " + v->dump());
        return std::nullopt;
    }
    if (const std::optional<RangeViolation> bad = rangeViolation(range, d)) {
        mSink.error(pointerOf(key), "expected " + bad->expected() + ", got " + v->dump());
        return std::nullopt;
    }
    return d;
}

std::optional<long long> JsonObjectReader::integer(const std::string& key, bool required,
                                                   std::optional<long long> inclusiveMin,
                                                   std::optional<long long> inclusiveMax) {
    const Json* v = lookup(key, required);
    if (!v) return std::nullopt;
    if (!v->is_number_integer()) {
        mSink.error(pointerOf(key), "expected an integer, got " + describeJsonType(*v));
        return std::nullopt;
    }
    if (v->is_number_unsigned() && v->get<unsigned long long>() > 9223372036854775807ULL) {
        mSink.error(pointerOf(key), "expected an integer, got " + v->dump() + " (too large)");
        return std::nullopt;
    }
    const long long i = v->get<long long>();
    if (inclusiveMax && i > *inclusiveMax) {
        mSink.error(pointerOf(key), "expected an integer <= " + std::to_string(*inclusiveMax) +
                                        ", got " + std::to_string(i));
        return std::nullopt;
    }
    if (inclusiveMin && i < *inclusiveMin) {
        mSink.error(pointerOf(key), "expected an integer >= " + std::to_string(*inclusiveMin) +
                                        ", got " + std::to_string(i));
        return std::nullopt;
    }
    return i;
}

std::optional<bool> JsonObjectReader::boolean(const std::string& key, bool required) {
    const Json* v = lookup(key, required);
    if (!v) return std::nullopt;
    if (!v->is_boolean()) {
        mSink.error(pointerOf(key), "expected true or false, got " + describeJsonType(*v));
        return std::nullopt;
    }
    return v->get<bool>();
}

const Json* JsonObjectReader::object(const std::string& key, bool required) {
    const Json* v = lookup(key, required);
    if (!v) return nullptr;
    if (!v->is_object()) {
        mSink.error(pointerOf(key), "expected an object, got " + describeJsonType(*v));
        return nullptr;
    }
    return v;
}

void JsonObjectReader::finish() {
    if (!mIsObject) return;
    for (auto it = mObject.begin(); it != mObject.end(); ++it)
        if (!mUsed.count(it.key())) mSink.error(pointerOf(it.key()), "unknown field");
}

namespace {

/// A character iterator over the text that records how far the parser has read, so that parser
/// callbacks can tell where they are (nlohmann's callbacks get no position).
class TrackedIterator {
public:
    using iterator_category = std::input_iterator_tag;
    using value_type = char;
    using difference_type = std::ptrdiff_t;
    using pointer = const char*;
    using reference = const char&;

    TrackedIterator(const char* p, const char** readUpTo) : mP(p), mReadUpTo(readUpTo) {}
    reference operator*() const { return *mP; }
    TrackedIterator& operator++() {
        *mReadUpTo = ++mP;
        return *this;
    }
    bool operator==(const TrackedIterator& o) const { return mP == o.mP; }
    bool operator!=(const TrackedIterator& o) const { return mP != o.mP; }

private:
    const char* mP;
    const char** mReadUpTo;
};

/// Byte offset of the opening quote of the string whose closing quote is at `close`.
size_t openingQuote(const std::string& text, size_t close) {
    for (size_t j = close; j-- > 0;) {
        if (text[j] != '"') continue;
        size_t backslashes = 0;
        while (backslashes < j && text[j - 1 - backslashes] == '\\') ++backslashes;
        if (backslashes % 2 == 0) return j;
    }
    return 0;
}

void lineAndColumn(const std::string& text, size_t offset, int& line, int& column);

/// Follows the parser through the document, so that an error can name the JSON pointer of the
/// value being read when it happened, and records every key repeated within one object (nlohmann
/// would silently keep the last).
class PointerTracker {
public:
    /// @param readUpTo how far the parser has read into text (see TrackedIterator).
    PointerTracker(const std::string& text, const std::string& fileName, const char** readUpTo)
        : mText(text), mFile(fileName), mReadUpTo(readUpTo) {}

    bool operator()(int depth, Json::parse_event_t event, Json& parsed) {
        (void)depth;
        switch (event) {
            case Json::parse_event_t::object_start:
            case Json::parse_event_t::array_start:
                mFrames.push_back({event == Json::parse_event_t::array_start, "", 0, {}});
                break;
            case Json::parse_event_t::key:
                if (!mFrames.empty()) {
                    mFrames.back().key = parsed.get<std::string>();
                    noteKey();
                }
                break;
            case Json::parse_event_t::object_end:
            case Json::parse_event_t::array_end:
                if (!mFrames.empty()) mFrames.pop_back();
                completeElement();
                break;
            case Json::parse_event_t::value:
                completeElement();
                break;
        }
        return true;
    }

    /// Pointer of the value the parser is in.
    std::string pointer() const {
        std::string p;
        for (const Frame& f : mFrames) {
            if (f.isArray)
                p += "/" + std::to_string(f.completed);
            else if (!f.key.empty())
                p += "/" + jsonPointerEscape(f.key);
        }
        return p;
    }

    /// One diagnostic per repeated key, in document order.
    const std::vector<Diagnostic>& duplicates() const { return mDuplicates; }

private:
    void completeElement() {
        if (!mFrames.empty() && mFrames.back().isArray) ++mFrames.back().completed;
    }
    /// The parser stands just past the key's closing quote.
    void noteKey() {
        Frame& f = mFrames.back();
        const size_t readTo = size_t(*mReadUpTo - mText.data());
        const size_t start = openingQuote(mText, readTo == 0 ? 0 : readTo - 1);
        const auto [first, fresh] = f.keyOffsets.emplace(f.key, start);
        if (fresh) return;
        Diagnostic d;
        d.file = mFile;
        lineAndColumn(mText, start, d.line, d.column);
        int firstLine = 0, firstColumn = 0;
        lineAndColumn(mText, first->second, firstLine, firstColumn);
        d.pointer = pointer();
        d.message = "duplicate key \"" + f.key + "\" in one object (first at line " +
                    std::to_string(firstLine) + ":" + std::to_string(firstColumn) +
                    "): expected each key once";
        mDuplicates.push_back(std::move(d));
    }
    struct Frame {
        bool isArray;
        std::string key;
        int completed;
        std::unordered_map<std::string, size_t> keyOffsets;  ///< objects: key -> byte offset
    };
    const std::string& mText;
    const std::string& mFile;
    const char** mReadUpTo;
    std::vector<Frame> mFrames;
    std::vector<Diagnostic> mDuplicates;
};

/// 1-based line and column of a byte offset, clamped to the last character of the text.
void lineAndColumn(const std::string& text, size_t offset, int& line, int& column) {
    line = 1;
    column = 1;
    size_t end = std::min(offset, text.size());
    // At the end of the text, point at its last character rather than past its final newline.
    while (end > 0 && end == text.size() && (text[end - 1] == '\n' || text[end - 1] == '\r')) --end;
    for (size_t i = 0; i < end; ++i) {
        if (text[i] == '\n') {
            ++line;
            column = 1;
        } else {
            ++column;
        }
    }
}

}  // namespace

InputFile readInputFile(const std::string& path) {
    InputFile out;
    // O_NONBLOCK: opening a FIFO without a writer returns at once instead of waiting for one.
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        out.problem = std::string("cannot be opened: ") + std::strerror(errno);
        return out;
    }
    struct stat st {};
    const auto fail = [&](std::string problem) {
        ::close(fd);
        out.problem = std::move(problem);
        return out;
    };
    if (::fstat(fd, &st) != 0) return fail(std::string("cannot be read: ") + std::strerror(errno));
    if (S_ISDIR(st.st_mode)) return fail("is a directory");
    if (!S_ISREG(st.st_mode)) {
        const char* kind = S_ISCHR(st.st_mode)    ? "a character device"
                           : S_ISBLK(st.st_mode)  ? "a block device"
                           : S_ISFIFO(st.st_mode) ? "a FIFO"
                           : S_ISSOCK(st.st_mode) ? "a socket"
                                                  : "a special file";
        return fail(std::string("is not a regular file (") + kind + ")");
    }
    const std::string tooLarge =
        "is larger than " + std::to_string(kMaxInputFileBytes >> 20) + " MiB";
    if (std::size_t(st.st_size) > kMaxInputFileBytes)
        return fail(tooLarge + " (" + std::to_string(st.st_size) + " bytes)");
    // Read one byte past the bound, so that a file growing meanwhile is still refused.
    std::string text(kMaxInputFileBytes + 1, '\0');
    std::size_t used = 0;
    while (used < text.size()) {
        const ssize_t n = ::read(fd, &text[used], text.size() - used);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) return fail(std::string("cannot be read: ") + std::strerror(errno));
        if (n == 0) break;
        used += std::size_t(n);
    }
    ::close(fd);
    if (used > kMaxInputFileBytes) {
        out.problem = tooLarge;
        return out;
    }
    text.resize(used);
    out.text = std::move(text);
    return out;
}

Json parseJsonWithComments(const std::string& text, const std::string& fileName) {
    const char* readUpTo = text.data();
    auto tracker = std::make_shared<PointerTracker>(text, fileName, &readUpTo);
    Diagnostic d;
    d.file = fileName;
    try {
        Json doc = Json::parse(
            TrackedIterator(text.data(), &readUpTo),
            TrackedIterator(text.data() + text.size(), &readUpTo),
            [tracker](int depth, Json::parse_event_t event, Json& parsed) {
                return (*tracker)(depth, event, parsed);
            },
            /*allow_exceptions*/ true, /*ignore_comments*/ true);
        if (!tracker->duplicates().empty()) throw ConfigError(tracker->duplicates());
        return doc;
    } catch (const Json::parse_error& e) {
        // e.byte is the 1-based offset just past the failing token.
        lineAndColumn(text, e.byte == 0 ? 0 : e.byte - 1, d.line, d.column);
        std::string what = e.what();
        // nlohmann prefixes "[json.exception.parse_error.101] parse error at line 1, column 2: ".
        const size_t colon = what.find(": ");
        d.message =
            "malformed JSON: " + (colon == std::string::npos ? what : what.substr(colon + 2));
    } catch (const Json::out_of_range& e) {
        // A number too large for a double (1e999): JSON has no infinities.
        d.message = "expected a finite number (" +
                    std::string(e.what()).substr(std::string(e.what()).find(']') + 2) + ")";
    }
    d.pointer = tracker->pointer();
    std::vector<Diagnostic> all = tracker->duplicates();  // found before the syntax error
    all.push_back(d);
    throw ConfigError(all);
}

}  // namespace blobflow
