#pragma once
// Strict parsing of numbers and simple text helpers; parse failures return false, never throw.
#include <string>
#include <string_view>
#include <vector>

namespace jr {

bool ParseDouble(std::string_view s, double* out);  // whole string must be a finite number
bool ParseInt(std::string_view s, long long* out);  // whole string must be an integer
std::string_view Trim(std::string_view s);
std::vector<std::string_view> SplitWhitespace(std::string_view s);
bool StartsWith(std::string_view s, std::string_view prefix);
// The fields of one CSV record on one line (RFC 4180 without line breaks inside fields): split
// on ',', a field in double quotes may hold ',' and "" for a quote; a trailing '\r' is dropped
// and a trailing ',' gives an empty last field.
std::vector<std::string> SplitCsvRecord(std::string_view line);

}  // namespace jr
