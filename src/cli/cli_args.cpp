#include "cli_args.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/parse_number.h"

#include <cmath>
#include <sstream>

namespace cutflow::cli {

std::string CliArgs::get(const std::string& name, const std::string& fallback) const {
  auto it = values.find(name);
  return it == values.end() ? fallback : it->second;
}

std::vector<std::string> CliArgs::get_all(const std::string& name) const {
  auto it = all_values.find(name);
  return it == all_values.end() ? std::vector<std::string>{} : it->second;
}

double CliArgs::get_double(const std::string& name, double fallback) const {
  auto it = values.find(name);
  if (it == values.end()) return fallback;
  const auto x = parse_double(it->second);
  if (!x || !std::isfinite(*x))
    throw ArgumentError(name + " expects a number, got '" + it->second + "'");
  return *x;
}

int CliArgs::get_int(const std::string& name, int fallback) const {
  auto it = values.find(name);
  if (it == values.end()) return fallback;
  const auto x = parse_integer(it->second);
  if (!x || *x < -(1LL << 30) || *x > (1LL << 30))
    throw ArgumentError(name + " expects an integer, got '" + it->second + "'");
  return static_cast<int>(*x);
}

CliArgs parse_cli_args(const std::vector<std::string>& args, const std::vector<CliOption>& spec) {
  CliArgs out;
  auto record = [&](const std::string& name, const std::string& value, bool repeatable) {
    if (out.values.count(name) && !repeatable)
      throw ArgumentError(name + " given more than once (it takes one value)");
    out.values[name] = value;
    out.all_values[name].push_back(value);
  };
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.size() < 2 || a.compare(0, 2, "--") != 0 || a == "--") {
      if (a.size() > 1 && a[0] == '-' && a != "-o")
        throw ArgumentError("unknown option '" + a + "'");
      if (a == "-o") {  // the one short alias: -o for --output
        if (i + 1 >= args.size()) throw ArgumentError("-o expects a value");
        record("--output", args[++i], false);
        continue;
      }
      out.positional.push_back(a);
      continue;
    }
    std::string name = a, value;
    bool inline_value = false;
    if (auto eq = a.find('='); eq != std::string::npos) {
      name = a.substr(0, eq);
      value = a.substr(eq + 1);
      inline_value = true;
    }
    const CliOption* opt = nullptr;
    for (const auto& o : spec)
      if (o.name == name) opt = &o;
    if (!opt) throw ArgumentError("unknown option '" + name + "' (see --help)");
    if (opt->value.empty()) {
      if (inline_value) throw ArgumentError(name + " takes no value");
      record(name, "", opt->repeatable);
    } else {
      if (!inline_value) {
        if (i + 1 >= args.size()) throw ArgumentError(name + " expects a value " + opt->value);
        value = args[++i];
      }
      record(name, value, opt->repeatable);
    }
  }
  return out;
}

std::string format_help(const std::string& usage, const std::string& description,
                        const std::vector<CliOption>& spec) {
  std::ostringstream os;
  os << "usage: " << usage << "\n\n" << description << "\n\noptions:\n";
  for (const auto& o : spec) {
    std::string lhs = o.name + (o.value.empty() ? "" : " " + o.value);
    os << "  " << lhs;
    for (size_t k = lhs.size(); k < 24; ++k) os << ' ';
    os << " " << o.help << "\n";
  }
  return os.str();
}

}  // namespace cutflow::cli
