#include "tests/support/usda_parser.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace blobflow::test {

UsdaSyntaxError::UsdaSyntaxError(const std::string& source, int line, int column,
                                 const std::string& message)
    : std::runtime_error(source + ":" + std::to_string(line) + ":" + std::to_string(column) +
                         ": error: " + message),
      mLine(line),
      mColumn(column) {}

// ---- values and lookups -----------------------------------------------------------------------

namespace {
std::runtime_error wrongKind(const UsdaValue& v, const char* wanted) {
    return std::runtime_error(std::string("usda value: expected ") + wanted + ", got " +
                              v.describe());
}
}  // namespace

double UsdaValue::asNumber() const {
    if (kind != Kind::Number) throw wrongKind(*this, "a number");
    return number;
}
int UsdaValue::asInt() const {
    const double n = asNumber();
    if (n != std::floor(n) || std::abs(n) > std::numeric_limits<int>::max())
        throw wrongKind(*this, "an integer");
    return static_cast<int>(n);
}
const std::string& UsdaValue::asString() const {
    if (kind != Kind::String && kind != Kind::Identifier) throw wrongKind(*this, "a string");
    return text;
}
const std::string& UsdaValue::asAssetPath() const {
    if (kind != Kind::AssetPath) throw wrongKind(*this, "an asset path");
    return text;
}
const std::string& UsdaValue::asPath() const {
    if (kind != Kind::Path) throw wrongKind(*this, "a path");
    return text;
}
const std::vector<UsdaValue>& UsdaValue::asArray() const {
    if (kind != Kind::Array) throw wrongKind(*this, "an array");
    return elements;
}
const std::vector<UsdaValue>& UsdaValue::asTuple() const {
    if (kind != Kind::Tuple) throw wrongKind(*this, "a tuple");
    return elements;
}
std::vector<double> UsdaValue::asNumbers() const {
    if (kind != Kind::Array && kind != Kind::Tuple) throw wrongKind(*this, "an array of numbers");
    std::vector<double> out;
    out.reserve(elements.size());
    for (const UsdaValue& e : elements) out.push_back(e.asNumber());
    return out;
}
std::vector<std::vector<double>> UsdaValue::asTupleArray(size_t n) const {
    std::vector<std::vector<double>> out;
    for (const UsdaValue& e : asArray()) {
        if (e.kind != Kind::Tuple || e.elements.size() != n)
            throw wrongKind(e, ("a tuple of " + std::to_string(n)).c_str());
        out.push_back(e.asNumbers());
    }
    return out;
}
const UsdaValue* UsdaValue::find(const std::string& key) const {
    for (size_t i = 0; i < keys.size(); ++i)
        if (keys[i] == key) return &elements[i];
    return nullptr;
}
std::string UsdaValue::describe() const {
    switch (kind) {
        case Kind::Number:
            return "number " + std::to_string(number);
        case Kind::String:
            return "string \"" + text + "\"";
        case Kind::Identifier:
            return "identifier " + text;
        case Kind::AssetPath:
            return "asset @" + text + "@";
        case Kind::Path:
            return "path <" + text + ">";
        case Kind::Tuple:
            return "tuple of " + std::to_string(elements.size());
        case Kind::Array:
            return "array of " + std::to_string(elements.size());
        case Kind::Dictionary:
            return "dictionary of " + std::to_string(elements.size());
    }
    return "value";
}

bool UsdaAttribute::isArray() const {
    return typeName.size() > 2 && typeName.compare(typeName.size() - 2, 2, "[]") == 0;
}
const UsdaValue& UsdaAttribute::sample(double t) const {
    if (defaultValue) return *defaultValue;
    const auto it = timeSamples.find(t);
    if (it == timeSamples.end())
        throw std::out_of_range("usda attribute " + name + ": no default and no sample at " +
                                std::to_string(t));
    return it->second;
}

template <typename T>
static const T* findByName(const std::vector<T>& items, const std::string& name) {
    for (const T& item : items)
        if (item.name == name) return &item;
    return nullptr;
}
const UsdaPrim* UsdaPrim::findChild(const std::string& n) const { return findByName(children, n); }
const UsdaAttribute* UsdaPrim::findAttribute(const std::string& n) const {
    return findByName(attributes, n);
}
const UsdaRelationship* UsdaPrim::findRelationship(const std::string& n) const {
    return findByName(relationships, n);
}
const UsdaAttribute& UsdaPrim::attribute(const std::string& n) const {
    if (const UsdaAttribute* a = findAttribute(n)) return *a;
    throw std::out_of_range("usda prim " + path + " has no attribute " + n);
}
const UsdaRelationship& UsdaPrim::relationship(const std::string& n) const {
    if (const UsdaRelationship* r = findRelationship(n)) return *r;
    throw std::out_of_range("usda prim " + path + " has no relationship " + n);
}

const UsdaPrim* UsdaLayer::findPrim(const std::string& path) const {
    if (path.size() < 2 || path[0] != '/') return nullptr;
    const std::vector<UsdaPrim>* level = &rootPrims;
    const UsdaPrim* prim = nullptr;
    size_t start = 1;
    while (start <= path.size()) {
        const size_t end = std::min(path.find('/', start), path.size());
        prim = findByName(*level, path.substr(start, end - start));
        if (!prim) return nullptr;
        level = &prim->children;
        start = end + 1;
    }
    return prim;
}
const UsdaPrim& UsdaLayer::prim(const std::string& path) const {
    if (const UsdaPrim* p = findPrim(path)) return *p;
    throw std::out_of_range("usda layer has no prim at " + path);
}

// ---- lexer ------------------------------------------------------------------------------------

namespace {

struct Token {
    enum class Kind { End, Identifier, Number, String, AssetPath, Path, Punct };
    Kind kind = Kind::End;
    std::string text;  ///< identifier, resolved string, path contents, or the punctuation char
    double number = 0.0;
    int line = 1, column = 1;

    bool is(char punct) const {
        return kind == Kind::Punct && text.size() == 1 && text[0] == punct;
    }
    bool isWord(const char* word) const { return kind == Kind::Identifier && text == word; }
    std::string describe() const {
        switch (kind) {
            case Kind::End:
                return "end of file";
            case Kind::String:
                return "string \"" + text + "\"";
            case Kind::AssetPath:
                return "asset path @" + text + "@";
            case Kind::Path:
                return "path <" + text + ">";
            default:
                return "'" + text + "'";
        }
    }
};

bool isIdentStart(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool isIdentChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }
bool isDigit(char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }

class Lexer {
public:
    Lexer(const std::string& text, const std::string& source) : mText(text), mSource(source) {}

    [[noreturn]] void fail(int line, int column, const std::string& message) const {
        throw UsdaSyntaxError(mSource, line, column, message);
    }
    /// Skips the header line "#usda VERSION" and returns VERSION.
    std::string header() {
        const size_t eol = std::min(mText.find('\n'), mText.size());
        const std::string first = mText.substr(0, eol);
        if (first.find_last_not_of(" \t\r") + 1 != 9 || first.compare(0, 9, "#usda 1.0") != 0)
            fail(1, 1, "expected the header '#usda 1.0'");
        mPos = eol;
        return "1.0";
    }
    const Token& peek() {
        if (!mHasPeek) {
            mPeek = lex();
            mHasPeek = true;
        }
        return mPeek;
    }
    Token next() {
        peek();
        mHasPeek = false;
        return mPeek;
    }

private:
    char at(size_t i) const { return i < mText.size() ? mText[i] : '\0'; }
    void advance(size_t n = 1) {
        for (; n > 0 && mPos < mText.size(); --n, ++mPos) {
            if (mText[mPos] == '\n') {
                ++mLine;
                mLineStart = mPos + 1;
            }
        }
    }
    Token lex() {
        for (;;) {  // whitespace and comments
            const char c = at(mPos);
            if (c == '#') {
                while (mPos < mText.size() && mText[mPos] != '\n') advance();
            } else if (mPos < mText.size() && std::isspace(static_cast<unsigned char>(c))) {
                advance();
            } else {
                break;
            }
        }
        Token t;
        t.line = mLine;
        t.column = static_cast<int>(mPos - mLineStart) + 1;
        if (mPos >= mText.size()) return t;  // Kind::End
        const char c = mText[mPos];
        if (isIdentStart(c)) {
            t.kind = Token::Kind::Identifier;
            lexIdentifier(t);
            if (t.text == "inf" || t.text == "nan") {
                t.kind = Token::Kind::Number;
                t.number = t.text == "inf" ? HUGE_VAL : std::nan("");
            }
        } else if (isDigit(c) || ((c == '-' || c == '+' || c == '.') && isDigit(at(mPos + 1))) ||
                   ((c == '-' || c == '+') && at(mPos + 1) == '.' && isDigit(at(mPos + 2)))) {
            lexNumber(t);
        } else if ((c == '-' || c == '+') && mText.compare(mPos + 1, 3, "inf") == 0 &&
                   !isIdentChar(at(mPos + 4))) {
            t.kind = Token::Kind::Number;
            t.text = mText.substr(mPos, 4);
            t.number = c == '-' ? -HUGE_VAL : HUGE_VAL;
            advance(4);
        } else if (c == '"' || c == '\'') {
            lexString(t);
        } else if (c == '@') {
            lexAssetPath(t);
        } else if (c == '<') {
            const size_t end = mText.find_first_of(">\n", mPos + 1);
            if (end == std::string::npos || mText[end] != '>')
                fail(t.line, t.column, "unterminated path: expected '>'");
            t.kind = Token::Kind::Path;
            t.text = mText.substr(mPos + 1, end - mPos - 1);
            advance(end + 1 - mPos);
        } else if (std::string("()[]{}=,:;.").find(c) != std::string::npos) {
            t.kind = Token::Kind::Punct;
            t.text = std::string(1, c);
            advance();
        } else {
            fail(t.line, t.column, std::string("unexpected character '") + c + "'");
        }
        return t;
    }
    void lexIdentifier(Token& t) {  // namespaced: a:b:c
        const size_t start = mPos;
        for (;;) {
            while (isIdentChar(at(mPos))) advance();
            if (at(mPos) == ':' && isIdentStart(at(mPos + 1)))
                advance();
            else
                break;
        }
        t.text = mText.substr(start, mPos - start);
    }
    void lexNumber(Token& t) {  // from_chars: independent of the locale, unlike strtod
        const char* begin = mText.data() + mPos;
        const char* last = mText.data() + mText.size();
        const char* digits = *begin == '+' ? begin + 1 : begin;  // from_chars takes no '+'
        if (*digits == '+') fail(t.line, t.column, "malformed number");
        const auto [end, error] = std::from_chars(digits, last, t.number);
        if (error != std::errc() || (end < last && isIdentStart(*end)))
            fail(t.line, t.column, "malformed number");
        t.kind = Token::Kind::Number;
        t.text.assign(begin, end);
        advance(static_cast<size_t>(end - begin));
    }
    void lexString(Token& t) {
        const char quote = at(mPos);
        const bool triple = at(mPos + 1) == quote && at(mPos + 2) == quote;
        advance(triple ? 3 : 1);
        t.kind = Token::Kind::String;
        for (;;) {
            const char c = at(mPos);
            if (mPos >= mText.size() || (!triple && c == '\n'))
                fail(t.line, t.column, "unterminated string");
            if (c == quote && (!triple || (at(mPos + 1) == quote && at(mPos + 2) == quote))) {
                advance(triple ? 3 : 1);
                return;
            }
            if (c == '\\') {
                const char e = at(mPos + 1);
                t.text += e == 'n' ? '\n' : e == 't' ? '\t' : e == 'r' ? '\r' : e;
                advance(2);
            } else {
                t.text += c;
                advance();
            }
        }
    }
    void lexAssetPath(Token& t) {
        const bool triple = mText.compare(mPos, 3, "@@@") == 0;
        const std::string delim = triple ? "@@@" : "@";
        const size_t begin = mPos + delim.size();
        const size_t end = mText.find(delim, begin);
        if (end == std::string::npos || mText.find('\n', begin) < end)
            fail(t.line, t.column, "unterminated asset path: expected " + delim);
        t.kind = Token::Kind::AssetPath;
        t.text = mText.substr(begin, end - begin);
        advance(end + delim.size() - mPos);
    }

    const std::string& mText;
    const std::string& mSource;
    size_t mPos = 0, mLineStart = 0;
    int mLine = 1;
    Token mPeek;
    bool mHasPeek = false;
};

// ---- parser -----------------------------------------------------------------------------------

bool isListOp(const Token& t) {
    return t.isWord("prepend") || t.isWord("append") || t.isWord("add") || t.isWord("delete") ||
           t.isWord("reorder");
}
bool isSpecifier(const Token& t) {
    return t.isWord("def") || t.isWord("over") || t.isWord("class");
}

class Parser {
public:
    Parser(const std::string& text, const std::string& source) : mLex(text, source) {}

    UsdaLayer layer() {
        UsdaLayer layer;
        layer.version = mLex.header();
        if (mLex.peek().is('(')) layer.metadata = metadata();
        while (mLex.peek().kind != Token::Kind::End) {
            if (!isSpecifier(mLex.peek())) fail(mLex.peek(), "expected def, over or class");
            prim("", layer.rootPrims);
        }
        return layer;
    }

private:
    [[noreturn]] void fail(const Token& at, const std::string& message) {
        mLex.fail(at.line, at.column, message + ", got " + at.describe());
    }
    Token expect(char punct) {
        if (!mLex.peek().is(punct)) fail(mLex.peek(), std::string("expected '") + punct + "'");
        return mLex.next();
    }
    Token expectKind(Token::Kind kind, const char* what) {
        if (mLex.peek().kind != kind) fail(mLex.peek(), std::string("expected ") + what);
        return mLex.next();
    }
    bool accept(char punct) {
        if (!mLex.peek().is(punct)) return false;
        mLex.next();
        return true;
    }
    /// ( key = value ; "doc" ; prepend key = value ... )
    UsdaMetadata metadata() {
        expect('(');
        UsdaMetadata out;
        while (!accept(')')) {
            if (accept(';')) continue;
            const Token& t = mLex.peek();
            if (t.kind == Token::Kind::String) {
                out["doc"] = value();
                continue;
            }
            if (isListOp(t)) mLex.next();
            const Token key = expectKind(Token::Kind::Identifier, "a metadata key or ')'");
            expect('=');
            if (!out.emplace(key.text, value()).second)
                fail(key, "duplicate metadata key '" + key.text + "'");
        }
        return out;
    }

    UsdaValue value() {
        const Token t = mLex.next();
        struct Nest {  // bounds recursion on hostile input such as 100000 '['
            int& depth;
            ~Nest() { --depth; }
        } nest{++mDepth};
        if (mDepth > 256) fail(t, "values nested too deep");
        UsdaValue v;
        switch (t.kind) {
            case Token::Kind::Number:
                v.kind = UsdaValue::Kind::Number;
                v.number = t.number;
                break;
            case Token::Kind::String:
            case Token::Kind::Identifier:
            case Token::Kind::AssetPath:
            case Token::Kind::Path:  // the value of a text token: its kind's, with its text
                v.kind = t.kind == Token::Kind::String       ? UsdaValue::Kind::String
                         : t.kind == Token::Kind::Identifier ? UsdaValue::Kind::Identifier
                         : t.kind == Token::Kind::AssetPath  ? UsdaValue::Kind::AssetPath
                                                             : UsdaValue::Kind::Path;
                v.text = t.text;
                break;
            case Token::Kind::Punct:
                if (t.is('(') || t.is('[')) {
                    const char close = t.is('(') ? ')' : ']';
                    v.kind = t.is('(') ? UsdaValue::Kind::Tuple : UsdaValue::Kind::Array;
                    while (!accept(close)) {  // trailing comma allowed
                        v.elements.push_back(value());
                        if (!mLex.peek().is(close)) expect(',');
                    }
                    break;
                }
                if (t.is('{')) {  // dictionary: { type key = value ... }
                    v.kind = UsdaValue::Kind::Dictionary;
                    while (!accept('}')) {
                        if (accept(';')) continue;
                        expectKind(Token::Kind::Identifier, "a dictionary value type");
                        if (accept('[')) expect(']');
                        const Token key = mLex.peek().kind == Token::Kind::String
                                              ? mLex.next()
                                              : expectKind(Token::Kind::Identifier, "a key");
                        expect('=');
                        v.keys.push_back(key.text);
                        v.elements.push_back(value());
                    }
                    break;
                }
                fail(t, "expected a value");
            case Token::Kind::End:
                fail(t, "expected a value");
        }
        return v;
    }

    /// def|over|class [Type] "name" [( metadata )] { contents }, appended to siblings.
    void prim(const std::string& parentPath, std::vector<UsdaPrim>& siblings) {
        UsdaPrim p;
        const Token spec = mLex.next();
        p.specifier = spec.text;
        p.line = spec.line;
        if (mLex.peek().kind == Token::Kind::Identifier) p.typeName = mLex.next().text;
        const Token name = expectKind(Token::Kind::String, "a quoted prim name");
        if (name.text.empty() || !isIdentStart(name.text[0]) ||
            name.text.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                        "0123456789_") != std::string::npos)
            fail(name, "a prim name must be an identifier");
        if (findByName(siblings, name.text)) fail(name, "prim specified twice");
        p.name = name.text;
        p.path = parentPath + "/" + p.name;
        if (mLex.peek().is('(')) p.metadata = metadata();
        expect('{');
        while (!accept('}')) {
            if (accept(';')) continue;
            const Token t = mLex.peek();
            if (isSpecifier(t))
                prim(p.path, p.children);
            else if (t.isWord("variantSet"))
                fail(t, "variant sets are not supported");
            else
                property(p);
        }
        siblings.push_back(std::move(p));
    }

    void property(UsdaPrim& p) {
        if (isListOp(mLex.peek())) {
            const Token op = mLex.next();
            if (op.isWord("reorder") &&
                !mLex.peek().isWord("rel")) {  // reorder nameChildren = [..]
                expectKind(Token::Kind::Identifier, "nameChildren or properties");
                expect('=');
                value();
                return;
            }
        }
        bool custom = false;
        if (mLex.peek().isWord("custom")) {
            mLex.next();
            custom = true;
        }
        std::string variability;
        const Token& v = mLex.peek();
        if (v.isWord("uniform") || v.isWord("varying") || v.isWord("config"))
            variability = mLex.next().text;
        if (mLex.peek().isWord("rel")) {
            mLex.next();
            relationship(p, custom);
            return;
        }
        const Token type = expectKind(Token::Kind::Identifier, "a property type");
        std::string typeName = type.text;
        if (accept('[')) {
            expect(']');
            typeName += "[]";
        }
        const Token name = expectKind(Token::Kind::Identifier, "an attribute name");
        UsdaAttribute* attr = nullptr;
        for (UsdaAttribute& a : p.attributes)
            if (a.name == name.text) attr = &a;
        if (!attr) {
            p.attributes.emplace_back();
            attr = &p.attributes.back();
            attr->name = name.text;
            attr->typeName = typeName;
            attr->custom = custom;
            attr->variability = variability;
            attr->line = name.line;
        } else if (attr->typeName != typeName || attr->variability != variability) {
            fail(type, "attribute " + name.text + " redeclared with another type or variability");
        }
        if (accept('.')) {
            const Token field = expectKind(Token::Kind::Identifier, "timeSamples or connect");
            expect('=');
            if (field.isWord("timeSamples")) {
                if (!attr->timeSamples.empty()) fail(field, "time samples given twice");
                timeSamples(*attr);
            } else if (field.isWord("connect")) {
                attr->connections = targetPaths(false);
            } else {
                fail(field, "expected timeSamples or connect");
            }
            return;
        }
        if (accept('=')) {
            if (attr->defaultValue) fail(name, "default value given twice");
            attr->defaultValue = value();
        }
        if (mLex.peek().is('(')) mergeMetadata(attr->metadata, name);
    }

    void mergeMetadata(UsdaMetadata& into, const Token& owner) {
        for (auto& [key, v] : metadata())
            if (!into.emplace(key, std::move(v)).second)
                fail(owner, "metadata '" + key + "' given twice for " + owner.text);
    }

    /// { time: value, ... } with an optional trailing comma.
    void timeSamples(UsdaAttribute& attr) {
        expect('{');
        while (!accept('}')) {
            const Token time = expectKind(Token::Kind::Number, "a time code or '}'");
            expect(':');
            if (!attr.timeSamples.emplace(time.number, value()).second)
                fail(time, "time sample " + time.text + " given twice");
            if (!mLex.peek().is('}')) expect(',');
        }
    }

    void relationship(UsdaPrim& p, bool custom) {
        const Token name = expectKind(Token::Kind::Identifier, "a relationship name");
        if (p.findRelationship(name.text)) fail(name, "relationship given twice");
        UsdaRelationship rel;
        rel.name = name.text;
        rel.custom = custom;
        rel.line = name.line;
        if (accept('=')) rel.targets = targetPaths(true);
        if (mLex.peek().is('(')) rel.metadata = metadata();
        p.relationships.push_back(std::move(rel));
    }

    /// </path>, [</a>, </b>], or (where allowed) None.
    std::vector<std::string> targetPaths(bool allowNone) {
        const Token at = mLex.peek();
        const UsdaValue v = value();
        if (v.kind == UsdaValue::Kind::Path) return {v.text};
        if (allowNone && v.isNone()) return {};
        std::vector<std::string> out;
        for (const UsdaValue& e :
             v.kind == UsdaValue::Kind::Array ? v.elements : std::vector<UsdaValue>{v}) {
            if (e.kind != UsdaValue::Kind::Path) fail(at, "expected a target path or [paths]");
            out.push_back(e.text);
        }
        return out;
    }

    Lexer mLex;
    int mDepth = 0;
};

}  // namespace

UsdaLayer parseUsda(const std::string& text, const std::string& sourceName) {
    return Parser(text, sourceName).layer();
}

UsdaLayer parseUsdaFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path + ": cannot open for reading");
    std::ostringstream s;
    s << in.rdbuf();
    return parseUsda(s.str(), path);
}

}  // namespace blobflow::test
