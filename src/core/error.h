#pragma once
// Error channels (docs/architecture.md): exceptions for misuse and bad files, Check() for bad
// options, success=false in result structs for algorithm failure.
#include <sstream>
#include <stdexcept>
#include <string>

namespace jr {

// A bad input file or value. The message names the file and the line or field at fault.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// Bad command-line usage (the CLI maps it to exit code 2).
class UsageError : public Error {
 public:
  explicit UsageError(const std::string& what) : Error(what) {}
};

namespace detail {
template <typename... Args>
std::string Concat(const Args&... args) {
  std::ostringstream os;
  (os << ... << args);
  return os.str();
}
}  // namespace detail

}  // namespace jr

// Throws jr::Error with the concatenated message when cond is false.
#define JR_CHECK(cond, ...)                                            \
  do {                                                                 \
    if (!(cond)) throw ::jr::Error(::jr::detail::Concat(__VA_ARGS__)); \
  } while (0)

#define JR_FAIL(...) throw ::jr::Error(::jr::detail::Concat(__VA_ARGS__))
