#include "core/field.h"

#include "core/value_error.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <stdexcept>

namespace blobflow {

const char* fieldTypeName(FieldType t) {
    // Indexed by FieldType, in its order.
    static constexpr const char* kNames[] = {
        "scalar",    "vec3",   "matrix", "track",   "matrix tracks", "value",
        "values",    "keys",   "number", "integer", "numbers",       "integers",
        "[x, y, z]", "choice", "string", "links",   "object",        "objects"};
    static_assert(std::size(kNames) == size_t(FieldType::Objects) + 1);
    return size_t(t) < std::size(kNames) ? kNames[size_t(t)] : "?";
}

namespace {

/// A bound as messages and the listing write it: whole numbers in full, others as %g.
std::string boundText(double x, bool whole) {
    if (!whole) return describeNumber(x);
    char b[32];
    std::snprintf(b, sizeof b, "%.0f", x);
    return b;
}

}  // namespace

std::optional<RangeViolation> rangeViolation(const NumberRange& r, double v) {
    if (r.above && !(v > *r.above))
        return RangeViolation{false, "> " + boundText(*r.above, r.whole)};
    if (r.min && !(v >= *r.min)) return RangeViolation{false, ">= " + boundText(*r.min, r.whole)};
    const bool fraction = r.whole && v != std::floor(v);
    if ((r.max && !(v <= *r.max)) || fraction) {
        // A whole number's maximum is always declared (param::integer, the Integer fields).
        const std::string bound = r.max ? "<= " + boundText(*r.max, r.whole) : "";
        return RangeViolation{r.whole, bound};
    }
    return std::nullopt;
}

void requireInRange(const Field& f, double v, const std::string& type) {
    const std::optional<RangeViolation> bad = rangeViolation(f.range(), v);
    if (!bad && std::isfinite(v)) return;
    const std::string expected =
        bad && bad->integer ? bad->expected() : "a finite number" + (bad ? " " + bad->bound : "");
    throw ValueError(type + ": " + f.name + " must be " + expected + ", got " + describeNumber(v));
}

std::string fieldNeedAndRange(const Field& f) {
    std::string s = f.need == FieldNeed::Required      ? std::string("required")
                    : f.need == FieldNeed::Alternative ? "unless " + f.def
                    : f.def.empty()                    ? std::string("optional")
                                                       : "default " + f.def;
    // Whole numbers in full, the largest a double holds exactly (a seed's limit) as 2^53, others
    // as %g.
    const bool whole = f.integral || f.type == FieldType::Integer || f.type == FieldType::Integers;
    const auto num = [whole](double x) {
        return whole && x == 9007199254740992.0 ? std::string("2^53") : boundText(x, whole);
    };
    const bool array = f.type == FieldType::Numbers || f.type == FieldType::Integers;
    // A whole number above m is one of at least floor(m) + 1: listed so ("> -1" reads badly).
    std::optional<double> min = f.min;
    if (whole && f.above && !min) min = std::floor(*f.above) + 1.0;
    std::string range;
    if (min && f.max) {
        range = "in [" + num(*min) + ", " + num(*f.max) + "]";
    } else if (f.above && f.max) {
        range = "in (" + num(*f.above) + ", " + num(*f.max) + "]";
    } else {
        if (f.above) range = "> " + num(*f.above);
        if (min) range = ">= " + num(*min);
        if (f.max) range += (range.empty() ? "" : ", ") + std::string("<= ") + num(*f.max);
    }
    if (range.empty()) return s;
    return s + ", " + (array ? "each " : "") + range;
}

std::string choiceList(const Field& f, bool quoted) {
    const size_t n = f.choices.size();
    std::string s;
    for (size_t i = 0; i < n; ++i) {
        s += i == 0 ? "" : i + 1 == n ? " or " : ", ";
        s += quoted ? "\"" + f.choices[i] + "\"" : f.choices[i];
    }
    return s;
}

const Field& FieldReader::declared(const Field& f, std::initializer_list<FieldType> as) const {
    if (std::find(mAllowed.begin(), mAllowed.end(), &f) == mAllowed.end())
        throw std::logic_error("field " + f.name + " is not declared for the object at " +
                               pointer());
    if (as.size() && std::find(as.begin(), as.end(), f.type) == as.end())
        throw std::logic_error("field " + f.name + " of the object at " + pointer() +
                               " is read as another type");
    return f;
}

const Json* FieldReader::object(const Field& f) {
    return mReader.object(declared(f, {FieldType::Object}).name, f.required());
}

std::optional<std::string> FieldReader::string(const Field& f) {
    return mReader.string(declared(f, {FieldType::Text, FieldType::Choice}).name, f.required());
}

std::optional<double> FieldReader::number(const Field& f) {
    return mReader.number(declared(f, {FieldType::Number}).name, f.required(), f.range());
}

std::optional<long long> FieldReader::integer(const Field& f, std::optional<double> max) {
    const auto whole = [](std::optional<double> x) {
        return x ? std::optional<long long>(static_cast<long long>(*x)) : std::nullopt;
    };
    return mReader.integer(declared(f, {FieldType::Integer}).name, f.required(), whole(f.min),
                           whole(max ? max : f.max));
}

int FieldReader::choice(const Field& f, std::string& given) {
    given = mReader.string(declared(f, {FieldType::Choice}).name, f.required()).value_or(f.def);
    const auto it = std::find(f.choices.begin(), f.choices.end(), given);
    return it == f.choices.end() ? -1 : int(it - f.choices.begin());
}

std::optional<std::vector<double>> FieldReader::numbers(const Field& f,
                                                        std::optional<double> maxOverride) {
    const Json* v = mReader.get(declared(f, {FieldType::Numbers, FieldType::Integers}).name);
    if (!v) return std::nullopt;
    if (!f.min || !(maxOverride || f.max))
        throw std::logic_error("field " + f.name + " of the object at " + pointer() +
                               " is read as an array without a declared range");
    const bool integers = f.type == FieldType::Integers;
    const double lo = *f.min, hi = maxOverride ? *maxOverride : *f.max;
    const std::string what = std::string(integers ? "integers" : "numbers") + " in [" +
                             describeNumber(lo) + ", " + describeNumber(hi) + "]";
    if (!v->is_array() || v->empty()) {
        sink().error(pointerOf(f),
                     "expected a non-empty array of " + what + ", got " + describeJsonType(*v));
        return std::nullopt;
    }
    std::vector<double> out;
    for (size_t i = 0; i < v->size(); ++i) {
        const Json& x = (*v)[i];
        const bool ok = (integers ? x.is_number_integer() : x.is_number()) &&
                        x.get<double>() >= lo && x.get<double>() <= hi;
        if (!ok) {
            sink().error(pointerOf(f) + "/" + std::to_string(i),
                         "expected one of " + what + ", got " + describeJsonType(x));
            return std::nullopt;
        }
        out.push_back(x.get<double>());
    }
    return out;
}

}  // namespace blobflow
