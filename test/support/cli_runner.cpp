#include "support/cli_runner.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace fs = std::filesystem;

namespace cutflow::test {

std::string cli_scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("cutflow_cli_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

RunResult run_cli(const std::string& args) {
  const std::string out = cli_scratch("stdout.txt"), err = cli_scratch("stderr.txt");
  const std::string cmd = shell_quote(CUTFLOW_CLI_PATH) + " " + args + " >" + shell_quote(out) +
                          " 2>" + shell_quote(err);
  RunResult r;
  const int raw = std::system(cmd.c_str());
  r.status = (raw != -1 && WIFEXITED(raw)) ? WEXITSTATUS(raw) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace cutflow::test
