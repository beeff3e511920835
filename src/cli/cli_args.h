#pragma once
// Minimal, strict command-line parsing shared by the subcommands: unknown options and missing
// values are ArgumentErrors (exit code 2), never silently ignored.

#include <map>
#include <string>
#include <vector>

namespace cutflow::cli {

struct CliOption {
  std::string name;         // "--iters"
  std::string value;        // placeholder for the value ("N"); empty for a flag
  std::string help;         // one line
  bool repeatable = false;  // may be given several times (every value kept, in order)
};

struct CliArgs {
  std::vector<std::string> positional;
  std::map<std::string, std::string> values;  // option → value ("" for flags); repeatable: the last
  std::map<std::string, std::vector<std::string>> all_values;  // option → every value, in order

  bool has(const std::string& name) const { return values.count(name) > 0; }
  /// Every value of `name` in command-line order (empty if absent).
  std::vector<std::string> get_all(const std::string& name) const;
  std::string get(const std::string& name, const std::string& fallback) const;
  double get_double(const std::string& name, double fallback) const;
  int get_int(const std::string& name, int fallback) const;
};

// Accepts "--name value" and "--name=value". Throws ArgumentError, also for an option given twice
// that is not `repeatable` (instead of the last one silently winning).
CliArgs parse_cli_args(const std::vector<std::string>& args, const std::vector<CliOption>& spec);
std::string format_help(const std::string& usage, const std::string& description,
                        const std::vector<CliOption>& spec);

int run_info(const std::vector<std::string>& args);     // cutflow info
int run_flow(const std::vector<std::string>& args);     // cutflow flow
int run_flatten(const std::vector<std::string>& args);  // cutflow flatten
int run_batch(const std::vector<std::string>& args);    // cutflow batch

/// The options `cutflow flow` takes (cutflow batch accepts them all and passes them on).
const std::vector<CliOption>& flow_option_spec();
/// Checks the values of flow options as `cutflow flow` does, without a mesh. Throws ArgumentError.
void validate_flow_options(const CliArgs& args);

#ifndef CUTFLOW_VERSION
#define CUTFLOW_VERSION "unknown"
#endif

}  // namespace cutflow::cli
