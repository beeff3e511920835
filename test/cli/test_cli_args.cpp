// The option parser (src/cli/cli_args.cpp): repeatable options keep every value in order; any
// other option given twice is an ArgumentError (exit 2), never "the last one wins".

#include <doctest/doctest.h>

#include "cli_args.h"  // src/cli (the parser is compiled into the tests too)
#include "cutflow/core/errors.h"

#include <string>
#include <vector>

using namespace cutflow;
using namespace cutflow::cli;

namespace {

const std::vector<CliOption> kSpec = {
    {"--output", "OUTDIR", "output"},
    {"--iters", "N", "iterations"},
    {"--quiet", "", "no progress"},
    {"--camera", "X,Y,Z", "a camera", true},
    {"--flag-many", "", "a repeatable flag", true},
};

}  // namespace

TEST_CASE("cli args: a repeatable option keeps every value, in command-line order") {
  const CliArgs a = parse_cli_args({"mesh.obj", "--camera", "1,2,3", "--iters=4", "--camera=4,5,6",
                                    "--camera", "7,8,9", "--flag-many", "--flag-many"},
                                   kSpec);
  CHECK(a.get_all("--camera") == std::vector<std::string>{"1,2,3", "4,5,6", "7,8,9"});
  CHECK(a.get_all("--flag-many") == std::vector<std::string>{"", ""});
  CHECK(a.get_all("--iters") == std::vector<std::string>{"4"});
  CHECK(a.get_all("--quiet").empty());
  CHECK(a.get_int("--iters", 0) == 4);
  CHECK(a.has("--camera"));
  CHECK(a.positional == std::vector<std::string>{"mesh.obj"});
}

TEST_CASE("cli args: a non-repeatable option given twice is refused, naming it") {
  const std::vector<std::vector<std::string>> twice = {
      {"--iters", "3", "--iters", "4"}, {"--iters=3", "--iters", "3"},  // even with the same value
      {"--quiet", "--quiet"},           {"-o", "a", "--output", "b"},   // -o is --output
      {"-o", "a", "-o", "a"},
  };
  for (const auto& argv : twice) {
    CAPTURE(argv.front());
    std::string message;
    try {
      parse_cli_args(argv, kSpec);
    } catch (const ArgumentError& e) {
      message = e.what();
    }
    CHECK(message.find("given more than once") != std::string::npos);
    CHECK(message.find(argv.front() == "-o" ? "--output" : argv.front().substr(0, 7)) !=
          std::string::npos);
  }
  CHECK_NOTHROW(parse_cli_args({"--iters", "3", "-o", "a"}, kSpec));
}
