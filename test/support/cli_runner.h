#pragma once
/// \file cli_runner.h
/// \brief Runs the built `cutflow` binary (CUTFLOW_CLI_PATH) for CLI tests, capturing its exit
/// status, stdout and stderr.

#include <string>

namespace cutflow::test {

struct RunResult {
  int status = -1;  ///< exit status; −1 if killed by a signal
  std::string out, err;
};

/// A path inside this test process's scratch directory (created on first use).
std::string cli_scratch(const std::string& name);
/// The whole content of a file ("" if unreadable).
std::string slurp(const std::string& path);
/// `s` quoted for /bin/sh.
std::string shell_quote(const std::string& s);
/// Runs `cutflow <args>` (args already quoted as needed).
RunResult run_cli(const std::string& args);

}  // namespace cutflow::test
