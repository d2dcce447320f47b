#include "tests/support/json_schema.h"

#include <cmath>
#include <set>

namespace blobflow::test {

namespace {

using nlohmann::json;

bool hasType(const json& v, const std::string& type) {
    if (type == "null") return v.is_null();
    if (type == "boolean") return v.is_boolean();
    if (type == "string") return v.is_string();
    if (type == "array") return v.is_array();
    if (type == "object") return v.is_object();
    if (type == "number") return v.is_number();
    if (type == "integer")
        return v.is_number_integer() ||
               (v.is_number_float() && std::floor(v.get<double>()) == v.get<double>());
    return false;
}

struct Validator {
    const json& root;
    std::vector<std::string> errors;

    void fail(const std::string& where, const std::string& what) {
        errors.push_back((where.empty() ? "/" : where) + ": " + what);
    }

    void check(const json& schema, const json& v, const std::string& where) {
        static const std::set<std::string> kKnown = {
            "$schema", "$id",      "title",    "description", "type",
            "const",   "enum",     "required", "properties",  "additionalProperties",
            "items",   "minItems", "maxItems", "minimum",     "minLength",
            "oneOf",   "$ref",     "$defs"};
        for (const auto& [key, value] : schema.items())
            if (!kKnown.count(key)) fail(where, "schema keyword \"" + key + "\" is not supported");
        if (auto it = schema.find("$ref"); it != schema.end()) {
            const std::string ref = it->get<std::string>();
            if (ref.rfind("#", 0) != 0) return fail(where, "only local $ref are supported");
            const json::json_pointer pointer(ref.substr(1));
            if (!root.contains(pointer)) return fail(where, "$ref " + ref + " not found");
            check(root.at(pointer), v, where);
        }
        if (auto it = schema.find("type"); it != schema.end()) {
            bool ok = false;
            if (it->is_string())
                ok = hasType(v, *it);
            else
                for (const json& t : *it) ok = ok || hasType(v, t);
            if (!ok) return fail(where, "expected type " + it->dump() + ", got " + v.dump());
        }
        if (auto it = schema.find("const"); it != schema.end() && *it != v)
            fail(where, "expected " + it->dump() + ", got " + v.dump());
        if (auto it = schema.find("enum"); it != schema.end()) {
            bool found = false;
            for (const json& e : *it) found = found || e == v;
            if (!found) fail(where, "expected one of " + it->dump() + ", got " + v.dump());
        }
        if (auto it = schema.find("minimum");
            it != schema.end() && v.is_number() && v.get<double>() < it->get<double>())
            fail(where, "expected >= " + it->dump() + ", got " + v.dump());
        if (auto it = schema.find("minLength");
            it != schema.end() && v.is_string() && v.get<std::string>().size() < it->get<size_t>())
            fail(where, "string shorter than " + it->dump());
        if (v.is_object()) {
            if (auto it = schema.find("required"); it != schema.end())
                for (const json& key : *it)
                    if (!v.contains(key.get<std::string>()))
                        fail(where, "required field \"" + key.get<std::string>() + "\" is missing");
            const json* props = schema.contains("properties") ? &schema["properties"] : nullptr;
            for (const auto& [key, value] : v.items()) {
                const std::string at = where + "/" + key;
                if (props && props->contains(key))
                    check((*props)[key], value, at);
                else if (schema.value("additionalProperties", true) == false)
                    fail(at, "field is not in the schema");
            }
        }
        if (v.is_array()) {
            if (auto it = schema.find("minItems");
                it != schema.end() && v.size() < it->get<size_t>())
                fail(where, "fewer than " + it->dump() + " items");
            if (auto it = schema.find("maxItems");
                it != schema.end() && v.size() > it->get<size_t>())
                fail(where, "more than " + it->dump() + " items");
            if (auto it = schema.find("items"); it != schema.end())
                for (size_t i = 0; i < v.size(); ++i)
                    check(*it, v[i], where + "/" + std::to_string(i));
        }
        if (auto it = schema.find("oneOf"); it != schema.end()) {
            int matches = 0;
            for (const json& option : *it) {
                Validator sub{root, {}};
                sub.check(option, v, where);
                matches += sub.errors.empty() ? 1 : 0;
            }
            if (matches != 1)
                fail(where, "matches " + std::to_string(matches) + " of oneOf, expected exactly 1");
        }
    }
};

}  // namespace

std::vector<std::string> validateJsonSchema(const nlohmann::json& schema,
                                            const nlohmann::json& instance) {
    Validator v{schema, {}};
    v.check(schema, instance, "");
    return v.errors;
}

}  // namespace blobflow::test
