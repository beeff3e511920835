// Tests of the built `cutflow` binary: exit codes, stdout and the one-line stderr contract.
// Only the `info` subcommand for now.

#include <doctest/doctest.h>

#include "support/test_paths.h"

#include "support/cli_runner.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

namespace fs = std::filesystem;

using namespace cutflow::test;

namespace {

std::string write_file(const std::string& name, const std::string& bytes) {
  const std::string path = cli_scratch(name);
  std::ofstream(path, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

std::string shared(const std::string& name) { return cutflow::test::shared_mesh(name); }

/// Exit code 3 with exactly one stderr line that names the file.
void check_refused_by_cli(const std::string& path, const std::string& extra = "") {
  CAPTURE(path);
  const RunResult r = run_cli("info " + shell_quote(path) + extra);
  CAPTURE(r.err);
  CHECK(r.status == 3);
  CHECK(r.err.rfind("cutflow: error: ", 0) == 0);
  CHECK(r.err.find(path) != std::string::npos);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK(r.out.empty());
}

}  // namespace

TEST_CASE("cli info: spot.obj --json prints one JSON object and exits 0") {
  const RunResult r = run_cli("info " + shell_quote(cutflow::test::bundled_spot()) + " --json");
  CAPTURE(r.err);
  CHECK(r.status == 0);
  REQUIRE(!r.out.empty());
  CHECK(r.out.front() == '{');
  CHECK(r.out.find("}\n") == r.out.size() - 2);  // one object, one line
  CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1);
  CHECK(r.out.find("\"vertices\":2930") != std::string::npos);
  CHECK(r.out.find("\"faces\":5856") != std::string::npos);
  CHECK(r.out.find("\"genus_per_component\":[0]") != std::string::npos);
  CHECK(r.err.empty());
}

TEST_CASE("cli info: text report of a genus-4 mesh" * doctest::test_suite("slow")) {
  const RunResult r = run_cli("info " + shell_quote(shared("fertility.off")));
  CHECK(r.status == 0);
  CHECK(r.out.find("genus:           4") != std::string::npos);
  CHECK(r.out.find("repairs:         none") != std::string::npos);
}

TEST_CASE("cli info: --help, missing MESH and unknown options") {
  RunResult r = run_cli("info --help");
  CHECK(r.status == 0);
  CHECK(r.out.find("usage: cutflow info MESH") != std::string::npos);
  CHECK(r.out.find("--no-repair") != std::string::npos);
  r = run_cli("info");
  CHECK(r.status == 2);
  CHECK(r.err.find("missing MESH") != std::string::npos);
  r = run_cli("info " + shell_quote(cutflow::test::bundled_spot()) + " --bogus");
  CHECK(r.status == 2);
  r = run_cli("info " + shell_quote(cutflow::test::bundled_spot()) + " --min-component-faces abc");
  CHECK(r.status == 2);
}

TEST_CASE("cli info: malformed files exit 3 with one line naming the file" *
          doctest::test_suite("slow")) {
  const std::string v3 = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  // Truncated binary STL: 80-byte header, count 5856, only 2 triangles of data.
  std::string stl(80, ' ');
  const std::uint32_t n = 5856;
  stl.append(reinterpret_cast<const char*>(&n), 4);  // little-endian host
  stl.append(100, '\0');
  check_refused_by_cli(write_file("trunc.stl", stl));
  check_refused_by_cli(write_file("nan.obj", v3 + "v nan 0 0\nf 1 2 3\n"));
  check_refused_by_cli(write_file("zero_index.obj", v3 + "f 0 1 2\n"));
  check_refused_by_cli(write_file("range_index.obj", v3 + "f 1 2 7\n"));
  check_refused_by_cli(write_file("range_index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n"));
  check_refused_by_cli(write_file("empty.off", ""));
  check_refused_by_cli(cli_scratch("missing.obj"));
  std::mt19937 rng(7);
  std::string noise(4096, '\0');
  for (char& c : noise) c = static_cast<char>(rng() & 0xff);
  check_refused_by_cli(write_file("random.obj", noise));
  check_refused_by_cli(write_file("random.stl", noise));
  check_refused_by_cli(write_file("one_byte.ply", "p"));
  check_refused_by_cli(write_file("lying.off", "OFF\n1000 1000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"));
  check_refused_by_cli(write_file(
      "lying.ply",
      "ply\nformat ascii 1.0\nelement vertex 30\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"));
  const std::string gz = slurp(shared("ship_DTC.stl.gz"));
  check_refused_by_cli(write_file("truncated.stl.gz", gz.substr(0, 30000)));
  check_refused_by_cli(shared("moebius.obj"));
}

TEST_CASE("cli info: a bowtie loads with repair and is refused with --no-repair") {
  const std::string path =
      write_file("bowtie.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv -1 0 0\nv 0 -1 0\nf 1 2 3\nf 1 4 5\n");
  const RunResult ok = run_cli("info " + shell_quote(path) + " --json");
  CHECK(ok.status == 0);
  CHECK(ok.out.find("\"split_nonmanifold_vertices\":1") != std::string::npos);
  check_refused_by_cli(path, " --no-repair");
}

TEST_CASE("cli info: --no-repair accepts a clean mesh, --min-component-faces filters" *
          doctest::test_suite("slow")) {
  RunResult r = run_cli("info " + shell_quote(shared("blobby_3cc.off")) + " --no-repair --json");
  CHECK(r.status == 0);
  CHECK(r.out.find("\"components\":3") != std::string::npos);
  r = run_cli("info " + shell_quote(shared("spider.obj")) + " --min-component-faces 30 --json");
  CHECK(r.status == 0);
  CHECK(r.out.find("\"removed_small_components\":4") != std::string::npos);  // 18 → 14
  r = run_cli("info " + shell_quote(shared("teapot.obj")) + " --no-repair");
  CHECK(r.status == 3);
  CHECK(r.err.find("repair disabled") != std::string::npos);
}
