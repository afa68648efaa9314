#pragma once
// The HTML page frame: inline style, a Content-Security-Policy that forbids every network load
// (images from the report folder only), optional inline script. No external resource, ever.
#include <string>
#include <vector>

namespace jr::report {

class Page {
 public:
  explicit Page(std::string title) : title_(std::move(title)) {}
  void Add(const std::string& html) { body_ += html; }
  void AddScript(const std::string& js) { script_ += js; }
  std::string Html() const;

 private:
  std::string title_, body_, script_;
};

// "What is missing" list (empty string when nothing is).
std::string MissingSection(const std::vector<std::string>& missing,
                           const std::vector<std::string>& warnings);

}  // namespace jr::report
