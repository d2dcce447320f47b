// A JSON Schema (2020-12) validator for the subset of keywords blobflow's documented schemas
// use, so that tests can validate real reports against docs/*.schema.json without a network or
// an extra package. A keyword it does not implement is reported as an error, never skipped.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace blobflow::test {

/// Problems of `instance` against `schema`, each "JSON pointer: message"; empty when it is valid.
/// Keywords: type (string or array; "integer" accepts integral numbers), const, enum, required,
/// properties, additionalProperties (boolean), items, minItems, maxItems, minimum, minLength,
/// oneOf, $ref ("#/..." within the schema), $defs; annotations $schema, $id, title,
/// description are ignored.
std::vector<std::string> validateJsonSchema(const nlohmann::json& schema,
                                            const nlohmann::json& instance);

}  // namespace blobflow::test
