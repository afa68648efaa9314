#include "io/json.h"

#include <cmath>

#include "core/fs.h"

namespace jr {

Json ParseJsonText(const std::string& text, const std::string& source) {
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    // Convert the byte offset into a line number for the message.
    size_t line = 1;
    const size_t end = std::min<size_t>(e.byte, text.size());
    for (size_t i = 0; i + 1 < end; ++i) line += text[i] == '\n';
    JR_FAIL(source, ":", line, ": not valid JSON (", e.what(), ")");
  } catch (const Json::exception& e) {
    // Syntactically fine but not representable, e.g. a number literal beyond double range
    // (out_of_range.406, found by fuzz_config); the parser reports no byte offset for it.
    JR_FAIL(source, ": not valid JSON (", e.what(), ")");
  }
}

Json LoadJsonFile(const std::filesystem::path& path) {
  return ParseJsonText(ReadFileToString(path), path.string());
}

std::string DumpJson(const Json& j) { return j.dump(2) + "\n"; }

JsonFields::JsonFields(const Json& j, std::string where) : j_(j), where_(std::move(where)) {
  JR_CHECK(j_.is_object(), where_, ": expected a JSON object, got ", j_.type_name());
}

const Json& JsonFields::Get(const std::string& key) {
  seen_.insert(key);
  auto it = j_.find(key);
  JR_CHECK(it != j_.end(), Where(key), ": required field is missing");
  return *it;
}

const Json& JsonFields::Raw(const std::string& key) { return Get(key); }

double JsonFields::Number(const std::string& key) {
  const Json& v = Get(key);
  JR_CHECK(v.is_number(), Where(key), ": expected a number, got ", v.type_name());
  const double d = v.get<double>();
  JR_CHECK(std::isfinite(d), Where(key), ": not a finite number");
  return d;
}
double JsonFields::Number(const std::string& key, double def) {
  if (!Has(key)) {
    seen_.insert(key);
    return def;
  }
  return Number(key);
}
long long JsonFields::Int(const std::string& key) {
  const Json& v = Get(key);
  JR_CHECK(v.is_number_integer(), Where(key), ": expected an integer, got ",
           v.is_number() ? "a fractional number" : v.type_name());
  return v.get<long long>();
}
long long JsonFields::Int(const std::string& key, long long def) {
  if (!Has(key)) {
    seen_.insert(key);
    return def;
  }
  return Int(key);
}
bool JsonFields::Bool(const std::string& key, bool def) {
  if (!Has(key)) {
    seen_.insert(key);
    return def;
  }
  const Json& v = Get(key);
  JR_CHECK(v.is_boolean(), Where(key), ": expected true or false, got ", v.type_name());
  return v.get<bool>();
}
std::string JsonFields::String(const std::string& key) {
  const Json& v = Get(key);
  JR_CHECK(v.is_string(), Where(key), ": expected a string, got ", v.type_name());
  return v.get<std::string>();
}
std::string JsonFields::String(const std::string& key, const std::string& def) {
  if (!Has(key)) {
    seen_.insert(key);
    return def;
  }
  return String(key);
}
std::vector<double> JsonFields::Numbers(const std::string& key, size_t n) {
  const Json& v = Get(key);
  JR_CHECK(v.is_array() && v.size() == n, Where(key), ": expected an array of ", n, " numbers");
  std::vector<double> out;
  for (size_t i = 0; i < n; ++i) {
    JR_CHECK(v[i].is_number(), Where(key), "[", i, "]: expected a number, got ", v[i].type_name());
    out.push_back(v[i].get<double>());
    JR_CHECK(std::isfinite(out.back()), Where(key), "[", i, "]: not a finite number");
  }
  return out;
}
std::vector<double> JsonFields::Numbers(const std::string& key, size_t n, std::vector<double> def) {
  if (!Has(key)) {
    seen_.insert(key);
    return def;
  }
  return Numbers(key, n);
}
JsonFields JsonFields::Object(const std::string& key) { return JsonFields(Get(key), Where(key)); }

void JsonFields::Finish() const {
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    JR_CHECK(seen_.count(it.key()), Where(it.key()), ": unknown key");
  }
}

namespace {
void MergeAt(Json& base, const Json& over, const std::string& source, const std::string& path) {
  JR_CHECK(over.is_object(), source, ": ", path.empty() ? "top level" : path,
           ": expected a JSON object, got ", over.type_name());
  for (auto it = over.begin(); it != over.end(); ++it) {
    const std::string key = path.empty() ? it.key() : path + "." + it.key();
    auto b = base.find(it.key());
    JR_CHECK(b != base.end(), source, ": unknown key ", key);
    const Json& v = it.value();
    if (b->is_object()) {
      MergeAt(*b, v, source, key);
    } else if (b->is_null()) {
      *b = v;
    } else if (b->is_number_float()) {
      JR_CHECK(v.is_number(), source, ": ", key, ": expected a number, got ", v.type_name());
      *b = v.get<double>();
    } else {
      const bool ok = (b->is_number_integer() && v.is_number_integer()) ||
                      (b->is_boolean() && v.is_boolean()) || (b->is_string() && v.is_string()) ||
                      (b->is_array() && v.is_array());
      JR_CHECK(ok, source, ": ", key, ": expected ",
               b->is_number_integer() ? "an integer" : b->type_name(), ", got ",
               v.is_number_float() ? "a fractional number" : v.type_name());
      *b = v;
    }
  }
}
}  // namespace

void MergeStrict(Json& base, const Json& overrides, const std::string& source) {
  MergeAt(base, overrides, source, "");
}

void ApplySetOverride(Json& base, const std::string& assignment) {
  const size_t eq = assignment.find('=');
  JR_CHECK(eq != std::string::npos && eq > 0, "--set ", assignment, ": expected key.path=value");
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  Json value;
  try {
    value = Json::parse(text);
  } catch (const Json::parse_error&) {
    value = text;
  } catch (const Json::exception& e) {
    // A number literal beyond double range (1e999): an error, not silently a string.
    JR_FAIL("--set ", assignment, ": value is not a representable number (", e.what(), ")");
  }
  // Build the nested override object from the dotted path.
  Json over = value;
  size_t end = key.size();
  while (true) {
    // end == 0: the key starts with '.' (an empty first component; without this check
    // rfind(., npos) found the same dot again and the loop never ended; fuzz_config found it).
    JR_CHECK(end > 0, "--set ", assignment, ": empty key component");
    const size_t dot = key.rfind('.', end - 1);
    const std::string part = key.substr(dot == std::string::npos ? 0 : dot + 1,
                                        end - (dot == std::string::npos ? 0 : dot + 1));
    JR_CHECK(!part.empty(), "--set ", assignment, ": empty key component");
    Json wrap = Json::object();
    wrap[part] = over;
    over = wrap;
    if (dot == std::string::npos) break;
    end = dot;
  }
  MergeStrict(base, over, "--set " + key);
}

}  // namespace jr
