#include "cli/args.h"

#include <cstdio>

#include "core/error.h"
#include "core/strings.h"

namespace jr::cli {

ArgParser::ArgParser(std::string command, std::string synopsis, std::string description)
    : command_(std::move(command)),
      synopsis_(std::move(synopsis)),
      description_(std::move(description)) {}

void ArgParser::Flag(const std::string& name, const std::string& help) {
  specs_[name] = {"", help, false, false};
  spec_order_.push_back(name);
}
void ArgParser::Option(const std::string& name, const std::string& metavar, const std::string& help,
                       bool repeatable) {
  specs_[name] = {metavar, help, true, repeatable};
  spec_order_.push_back(name);
}
void ArgParser::Positional(const std::string& name, const std::string& help, bool required,
                           bool variadic) {
  if (variadic_) throw std::logic_error("ArgParser: a positional after the variadic one");
  variadic_ = variadic;
  pos_specs_.emplace_back(name, help);
  if (required) ++required_positionals_;
}

std::string ArgParser::Help() const {
  std::string s = "usage: jointrecon " + command_ + " " + synopsis_ + "\n\n" + description_ + "\n";
  if (!pos_specs_.empty()) {
    s += "\narguments:\n";
    for (const auto& [n, h] : pos_specs_)
      s += "  " + n + std::string(n.size() < 22 ? 22 - n.size() : 1, ' ') + h + "\n";
  }
  s += "\noptions:\n";
  for (const auto& n : spec_order_) {
    const Spec& sp = specs_.at(n);
    std::string left = "--" + n + (sp.takes_value ? " " + sp.metavar : "");
    s += "  " + left + std::string(left.size() < 22 ? 22 - left.size() : 1, ' ') + sp.help +
         (sp.repeatable ? " (repeatable)" : "") + "\n";
  }
  s += "  --help                show this help\n";
  return s;
}

bool ArgParser::Parse(int argc, char** argv) {
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(Help().c_str(), stdout);
      return false;
    }
    if (StartsWith(a, "--") && a.size() > 2) {
      std::string name = a.substr(2), value;
      bool has_inline = false;
      if (auto eq = name.find('='); eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        has_inline = true;
      }
      auto it = specs_.find(name);
      if (it == specs_.end())
        throw UsageError(command_ + ": unknown option --" + name + " (see --help)");
      if (!it->second.takes_value) {
        if (has_inline) throw UsageError(command_ + ": --" + name + " takes no value");
        values_[name].push_back("1");
        continue;
      }
      if (!has_inline) {
        if (i + 1 >= argc)
          throw UsageError(command_ + ": --" + name + " needs a value " + it->second.metavar);
        value = argv[++i];
      }
      if (!it->second.repeatable && values_.count(name))
        throw UsageError(command_ + ": --" + name + " given twice");
      values_[name].push_back(value);
    } else {
      positionals_.push_back(a);
    }
  }
  if (positionals_.size() < required_positionals_)
    throw UsageError(command_ + ": missing argument " + pos_specs_[positionals_.size()].first +
                     " (see --help)");
  if (!variadic_ && positionals_.size() > pos_specs_.size())
    throw UsageError(command_ + ": unexpected argument '" + positionals_[pos_specs_.size()] + "'");
  return true;
}

std::optional<std::string> ArgParser::Get(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second.back();
}
std::string ArgParser::GetOr(const std::string& name, const std::string& def) const {
  return Get(name).value_or(def);
}
const std::vector<std::string>& ArgParser::GetAll(const std::string& name) const {
  static const std::vector<std::string> kEmpty;
  auto it = values_.find(name);
  return it == values_.end() ? kEmpty : it->second;
}
double ArgParser::GetDouble(const std::string& name, double def) const {
  auto v = Get(name);
  if (!v) return def;
  double d;
  if (!ParseDouble(*v, &d))
    throw UsageError(command_ + ": --" + name + ": '" + *v + "' is not a number");
  return d;
}
long long ArgParser::GetInt(const std::string& name, long long def) const {
  auto v = Get(name);
  if (!v) return def;
  long long d;
  if (!ParseInt(*v, &d))
    throw UsageError(command_ + ": --" + name + ": '" + *v + "' is not an integer");
  return d;
}

}  // namespace jr::cli
