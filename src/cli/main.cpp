// cutflow command-line entry point: dispatches to a subcommand and maps every error to one
// stderr line and a documented exit code (0 ok, 1 other, 2 bad arguments, 3 invalid input,
// 4 numerical failure, 5 output cannot be written, 130 interrupted).

#include "cli_args.h"

#include "cutflow/core/errors.h"

#include <iostream>
#include <new>

namespace {

const char* kUsage =
    "usage: cutflow <command> [options]\n"
    "\n"
    "Finds low-distortion cuts of a surface mesh (Sharp & Crane 2018, Variational Surface "
    "Cutting).\n"
    "\n"
    "commands:\n"
    "  info MESH [--json]          load and repair a mesh, print its report\n"
    "  flow MESH -o OUTDIR [...]   run the conformal cut flow, flatten, write cut and report\n"
    "  flatten MESH --labels FILE -o OUTDIR   flatten a given cut without running the flow\n"
    "  batch INPUT... -o OUT [...] run flow on many meshes, each in its own process, resumable\n"
    "\n"
    "Run 'cutflow <command> --help' for the options of a command.\n"
    "exit codes: 0 success, 1 other failure, 2 bad arguments, 3 invalid input,\n"
    "            4 numerical failure, 5 output cannot be written, 130 interrupted\n"
    "            (batch: 0 all ok, 1 some not ok, 2, 5, 130)\n";

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    std::cerr << kUsage;
    return static_cast<int>(cutflow::ExitCode::BadArguments);
  }
  const std::string command = args.front();
  args.erase(args.begin());
  try {
    if (command == "--help" || command == "-h" || command == "help") {
      std::cout << kUsage;
      return 0;
    }
    if (command == "--version") {
      std::cout << "cutflow " << CUTFLOW_VERSION << "\n";
      return 0;
    }
    if (command == "info") return cutflow::cli::run_info(args);
    if (command == "flow") return cutflow::cli::run_flow(args);
    if (command == "flatten") return cutflow::cli::run_flatten(args);
    if (command == "batch") return cutflow::cli::run_batch(args);
    throw cutflow::ArgumentError("unknown command '" + command + "' (see cutflow --help)");
  } catch (const std::bad_alloc&) {
    std::cerr << "cutflow: error: out of memory\n";
    return static_cast<int>(cutflow::ExitCode::OtherFailure);
  } catch (const std::exception& e) {
    std::cerr << "cutflow: error: " << e.what() << "\n";
    return static_cast<int>(cutflow::exit_code_for(e));
  }
}
