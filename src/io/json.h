#pragma once
// JSON helpers shared by every loader: parse with file/line errors, strict typed field access that
// names the field at fault, and strict merging of config overrides (unknown keys are errors).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "core/error.h"

namespace jr {

using Json = nlohmann::json;

// Parses a JSON file; errors name the file and the byte offset/line of a syntax error.
Json LoadJsonFile(const std::filesystem::path& path);
Json ParseJsonText(const std::string& text, const std::string& source);
// Serialises with 2-space indentation and a trailing newline.
std::string DumpJson(const Json& j);

// Reads fields of one JSON object, naming "<where>.<key>" in every error, and reports keys it was
// never asked for as unknown (call Finish()).
class JsonFields {
 public:
  JsonFields(const Json& j, std::string where);
  bool Has(const std::string& key) const { return j_.contains(key); }
  const Json& Raw(const std::string& key);  // required, any type
  double Number(const std::string& key);
  double Number(const std::string& key, double def);
  long long Int(const std::string& key);
  long long Int(const std::string& key, long long def);
  bool Bool(const std::string& key, bool def);
  std::string String(const std::string& key);
  std::string String(const std::string& key, const std::string& def);
  // A fixed-size array of numbers, e.g. a 3-vector.
  std::vector<double> Numbers(const std::string& key, size_t n);
  std::vector<double> Numbers(const std::string& key, size_t n, std::vector<double> def);
  JsonFields Object(const std::string& key);
  const std::string& where() const { return where_; }
  std::string Where(const std::string& key) const { return where_ + "." + key; }
  void Finish() const;  // throws if the object has keys that were not read

 private:
  const Json& Get(const std::string& key);
  const Json& j_;
  std::string where_;
  std::set<std::string> seen_;
};

// Merges `overrides` into `base`. Every key of overrides must exist in base (else error naming
// "<source>: unknown key a.b.c"), and its value must have the same JSON type (integers are accepted
// for floating-point fields; null in base accepts anything). Objects merge recursively; arrays and
// scalars are replaced.
void MergeStrict(Json& base, const Json& overrides, const std::string& source);

// Applies one "--set a.b.c=value" assignment. The value is parsed as JSON when it parses
// (numbers, true/false, null, arrays, objects, quoted strings), otherwise taken as a plain string.
void ApplySetOverride(Json& base, const std::string& assignment);

}  // namespace jr
