#pragma once
// A small strict command-line parser: --name value, --name=value, repeated options, flags and
// positionals. Unknown options and missing values throw jr::UsageError (exit code 2).
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace jr::cli {

class ArgParser {
 public:
  ArgParser(std::string command, std::string synopsis, std::string description);
  void Flag(const std::string& name, const std::string& help);
  void Option(const std::string& name, const std::string& metavar, const std::string& help,
              bool repeatable = false);
  // variadic: the last positional, taking every remaining argument (SEQ..., SCENE.json...).
  void Positional(const std::string& name, const std::string& help, bool required = true,
                  bool variadic = false);

  // Returns false if --help was given (help already printed to stdout).
  bool Parse(int argc, char** argv);

  bool Has(const std::string& name) const { return values_.count(name) > 0; }
  std::optional<std::string> Get(const std::string& name) const;
  std::string GetOr(const std::string& name, const std::string& def) const;
  const std::vector<std::string>& GetAll(const std::string& name) const;
  double GetDouble(const std::string& name, double def) const;
  long long GetInt(const std::string& name, long long def) const;
  const std::vector<std::string>& positionals() const { return positionals_; }
  std::string Help() const;

 private:
  struct Spec {
    std::string metavar, help;
    bool takes_value = false, repeatable = false;
  };
  std::string command_, synopsis_, description_;
  std::map<std::string, Spec> specs_;
  std::vector<std::string> spec_order_;
  std::vector<std::pair<std::string, std::string>> pos_specs_;
  size_t required_positionals_ = 0;
  bool variadic_ = false;
  std::map<std::string, std::vector<std::string>> values_;
  std::vector<std::string> positionals_;
};

}  // namespace jr::cli
