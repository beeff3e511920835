// Tests of `cutflow batch` (and the flow exit codes it relies on) through the built binary:
// statuses and exit codes of a mixed list, resume, timeout, shards and merge, interruption.

#include <doctest/doctest.h>

#include "support/cli_runner.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

using namespace cutflow::test;
namespace fs = std::filesystem;

namespace {

std::string spot() { return std::string(CUTFLOW_TEST_DATA_DIR) + "/../../examples/data/spot.obj"; }

bool contains(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

// A fresh scratch folder.
std::string fresh(const std::string& name) {
  const std::string dir = cli_scratch(name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// The string value of `key` in a JSON line written by cutflow (no escapes in the tests' paths).
std::string field(const std::string& line, const std::string& key) {
  const std::string k = "\"" + key + "\":\"";
  const size_t a = line.find(k);
  if (a == std::string::npos) return "?";
  const size_t b = line.find('"', a + k.size());
  return line.substr(a + k.size(), b - a - k.size());
}

// "input" → the value of `key` on every line of a summary.jsonl (each input must appear once).
std::map<std::string, std::string> column(const std::string& summary, const std::string& key) {
  std::map<std::string, std::string> out;
  std::istringstream in(slurp(summary));
  std::string line;
  while (std::getline(in, line)) {
    const std::string input = field(line, "input");
    CHECK_MESSAGE(out.count(input) == 0, "input listed twice: " << input);
    out[input] = field(line, key);
  }
  return out;
}

std::map<std::string, std::string> statuses(const std::string& summary) {
  return column(summary, "status");
}

size_t count_lines(const std::string& text) {
  size_t n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

// Starts the cutflow binary with `args`, stdout/stderr to /dev/null; returns its pid.
pid_t spawn_cli(const std::vector<std::string>& args) {
  std::vector<std::string> all = {CUTFLOW_CLI_PATH};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    FILE* null = std::fopen("/dev/null", "w");
    if (null) {
      dup2(fileno(null), STDOUT_FILENO);
      dup2(fileno(null), STDERR_FILENO);
    }
    execv(CUTFLOW_CLI_PATH, argv.data());
    _exit(127);
  }
  return pid;
}

int wait_exit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST_CASE("batch: a list with a good mesh, garbage, a duplicate and a missing file") {
  const std::string dir = fresh("batch_list");
  write(dir + "/garbage.obj", "this is not a mesh\n");
  write(dir + "/list.txt", "# inputs\n" + spot() + "\n" + dir + "/garbage.obj\n\n" + spot() + "\n" +
                               dir + "/missing.obj\n" + dir + "\n");
  const std::string out = dir + "/out";
  const RunResult r = run_cli("batch --list " + shell_quote(dir + "/list.txt") + " -o " +
                              shell_quote(out) + " -j 2 --iters 2 --length 1");  // one flow
  CAPTURE(r.err);
  CHECK(r.status == 1);  // some inputs are not ok
  const auto st = statuses(out + "/summary.jsonl");
  CHECK(st.size() == 4);  // the duplicate spot is listed once
  CHECK(st.at(spot()) == "ok");
  CHECK(st.at(dir + "/garbage.obj") == "refused");
  CHECK(st.at(dir + "/missing.obj") == "refused");
  CHECK(st.at(dir) == "refused");  // a directory in a list
  CHECK(contains(r.err, "listed more than once"));
  const std::string summary = slurp(out + "/summary.jsonl");
  CHECK(contains(summary, "\"exit_code\":3"));  // the garbage was refused by the child
  CHECK(contains(summary, "no faces found"));
  CHECK(contains(summary, "no such file"));
  CHECK(contains(summary, "\"vertices\":2930"));
  CHECK(contains(summary, "\"peak_rss_kb\":"));
  const std::string csv = slurp(out + "/summary.csv");
  CHECK(count_lines(csv) == 5);  // header + one row per input
  CHECK(csv.rfind("input,output,status,exit_code,reason,vertices,faces,repairs,charts,", 0) == 0);
  CHECK(contains(csv, ",peak_rss_kb,remeshed,remeshed_faces\n"));
  CHECK(contains(summary, "\"remeshed\":false,\"remeshed_faces\":null"));  // spot: clean
  CHECK(contains(slurp(out + "/index.html"), "<table"));
  // Named after the path as given, separators mapped.
  const std::string folder = column(out + "/summary.jsonl", "output").at(spot());
  // The index shows each run's preview.png, linking to its report.html.
  const std::string rel = fs::path(folder).filename().string();
  CHECK(contains(slurp(out + "/index.html"),
                 "<a href=\"" + rel + "/report.html\"><img src=\"" + rel + "/preview.png\""));
  CHECK(fs::path(folder).parent_path() == fs::path(out));
  CHECK(contains(folder, "examples__data__spot.obj"));
  CHECK(fs::exists(folder + "/report.json"));
  CHECK(fs::exists(folder + "/batch.json"));
  CHECK(fs::exists(folder + "/log.txt"));
}

TEST_CASE("batch: only good inputs exit 0, a bad flow option is refused once, before any input") {
  const std::string dir = fresh("batch_good");
  const RunResult ok = run_cli("batch " + shell_quote(spot()) + " -o " + shell_quote(dir + "/out") +
                               " --iters 0 --no-flatten --quiet");
  CAPTURE(ok.err);
  CHECK(ok.status == 0);
  CHECK(ok.err.empty());  // --quiet silences the batch
  const RunResult bad = run_cli("batch " + shell_quote(spot()) + " -o " +
                                shell_quote(dir + "/bad") + " --energy nonsense");
  CHECK(bad.status == 2);
  CHECK(!fs::exists(dir + "/bad"));
  CHECK(run_cli("batch " + shell_quote(spot()) + " -o " + shell_quote(dir + "/x") + " --shard 2/2")
            .status == 2);
  CHECK(
      run_cli("batch " + shell_quote(spot()) + " -o " + shell_quote(dir + "/x") + " -j 0").status ==
      2);
  // OUT under a regular file cannot be created: exit 5.
  write(dir + "/file", "x");
  CHECK(run_cli("batch " + shell_quote(spot()) + " -o " + shell_quote(dir + "/file/out")).status ==
        5);
}

TEST_CASE("batch: a rerun skips complete inputs, changed options and --retry-failed rerun") {
  const std::string dir = fresh("batch_resume");
  write(dir + "/garbage.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n");
  const std::string out = dir + "/out";
  const std::string inputs = shell_quote(spot()) + " " + shell_quote(dir + "/garbage.off");
  const std::string base =
      "batch " + inputs + " -o " + shell_quote(out) + " --no-flatten --length 1";
  const RunResult first = run_cli(base + " --iters 1");
  CAPTURE(first.err);
  REQUIRE(first.status == 1);
  const std::string folder = column(out + "/summary.jsonl", "output").at(spot());
  const std::string report = slurp(folder + "/report.json");
  REQUIRE(!report.empty());

  const RunResult again = run_cli(base + " --iters 1 -j 1");  // -j is not part of the key
  CAPTURE(again.err);
  CHECK(again.status == 1);
  CHECK(slurp(folder + "/report.json") == report);  // not rerun
  CHECK(contains(again.err, "spot.obj  (done before)"));
  CHECK(contains(again.err, "garbage.off  (done before)"));
  CHECK(count_lines(slurp(out + "/summary.jsonl")) == 2);

  const RunResult retry = run_cli(base + " --iters 1 --retry-failed");
  CHECK(contains(retry.err, "spot.obj  (done before)"));
  CHECK(!contains(retry.err, "garbage.off  (done before)"));

  // The default --remesh (auto) is part of the key: given explicitly it is the same run.
  CHECK(contains(run_cli(base + " --iters 1 --remesh auto").err, "spot.obj  (done before)"));
  CHECK(!contains(run_cli(base + " --iters 1 --remesh none").err, "spot.obj  (done before)"));

  const RunResult changed = run_cli(base + " --iters 2");
  CHECK(!contains(changed.err, "spot.obj  (done before)"));
  CHECK(slurp(folder + "/report.json") != report);
  CHECK(contains(slurp(folder + "/report.json"), "\"max_iterations\":2"));
  const auto st = statuses(out + "/summary.jsonl");
  CHECK(st.size() == 2);
}

TEST_CASE("batch: a timeout kills the child and the batch goes on") {
  const std::string dir = fresh("batch_timeout");
  write(dir + "/garbage.obj", "v 0 0 0\n");
  const auto t0 = std::chrono::steady_clock::now();
  const RunResult r =
      run_cli("batch " + shell_quote(spot()) + " " + shell_quote(dir + "/garbage.obj") + " -o " +
              shell_quote(dir + "/out") + " --timeout 1 --iters 100000 --stop-tol 0 --no-flatten");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  CAPTURE(r.err);
  CHECK(r.status == 1);
  CHECK(seconds < 10);
  const auto st = statuses(dir + "/out/summary.jsonl");
  CHECK(st.at(spot()) == "timeout");
  CHECK(st.at(dir + "/garbage.obj") == "refused");
  CHECK(contains(slurp(dir + "/out/summary.jsonl"), "timed out after 1 s"));
}

TEST_CASE("batch: two shards cover a directory exactly once and merge, colliding names differ") {
  const std::string dir = fresh("batch_shards");
  const std::string in = dir + "/in";
  fs::create_directories(in + "/a");
  fs::create_directories(in + "/b/c");
  // An octahedron: the flow's smallest closed input, so that 18 runs stay fast.
  const std::string bytes =
      "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\nf 1 3 5\nf 3 2 5\nf 2 4 5\n"
      "f 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";
  for (const char* rel :
       {"one.obj", "a/two.obj", "a__two.obj", "b/c/three.obj", "b/four.obj", "five.obj"})
    write(in + "/" + rel, bytes);
  write(in + "/notes.txt", "not a mesh: skipped by the directory search\n");
  const std::string flags = " --iters 0 --no-flatten --quiet";
  const RunResult all =
      run_cli("batch " + shell_quote(in) + " -o " + shell_quote(dir + "/all") + flags);
  CAPTURE(all.err);
  REQUIRE(all.status == 0);
  const auto every = statuses(dir + "/all/summary.jsonl");
  CHECK(every.size() == 6);
  // a/two.obj and a__two.obj map to the same name: both get a hash suffix.
  std::set<std::string> folders;
  for (const auto& e : fs::directory_iterator(dir + "/all"))
    if (e.is_directory()) folders.insert(e.path().filename().string());
  CHECK(folders.size() == 6);
  CHECK(folders.count("one.obj") == 1);
  CHECK(folders.count("b__c__three.obj") == 1);
  CHECK(folders.count("a__two.obj") == 0);

  std::map<std::string, std::string> covered;
  for (int i = 0; i < 2; ++i) {
    const std::string o = dir + "/shard" + std::to_string(i);
    const RunResult r = run_cli("batch " + shell_quote(in) + " -o " + shell_quote(o) + " --shard " +
                                std::to_string(i) + "/2" + flags);
    CHECK(r.status == 0);
    for (const auto& [input, status] : statuses(o + "/summary.jsonl")) {
      CHECK_MESSAGE(covered.count(input) == 0, "in both shards: " << input);
      covered[input] = status;
    }
  }
  CHECK(covered == every);
  const RunResult merged =
      run_cli("batch --merge " + shell_quote(dir + "/shard0") + " " + shell_quote(dir + "/shard1") +
              " -o " + shell_quote(dir + "/merged"));
  CHECK(merged.status == 0);
  CHECK(statuses(dir + "/merged/summary.jsonl") == every);
  CHECK(count_lines(slurp(dir + "/merged/summary.csv")) == 7);
}

TEST_CASE("flow: SIGINT writes the best state so far and exits 130, unwritable -o exits 5") {
  const std::string dir = fresh("flow_sigint");
  const pid_t pid = spawn_cli({"flow", spot(), "-o", dir + "/out", "--iters", "100000",
                               "--stop-tol", "0", "--no-flatten", "--quiet"});
  // Wait until the flow is iterating (its handler is installed long before the first report).
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  kill(pid, SIGINT);
  CHECK(wait_exit(pid) == 130);
  const std::string report = slurp(dir + "/out/report.json");
  CHECK(contains(report, "\"status\":\"interrupted\""));
  CHECK(contains(report, "\"stop_reason\":\"interrupted\""));
  CHECK(contains(report, "\"schema\":1"));
  CHECK(contains(report, "\"cutflow_version\":\""));
  CHECK(fs::exists(dir + "/out/cut.obj"));
  CHECK(fs::exists(dir + "/out/fields.ply"));

  write(dir + "/file", "x");
  const RunResult r = run_cli("flow " + shell_quote(spot()) + " -o " +
                              shell_quote(dir + "/file/out") + " --iters 0 --quiet");
  CHECK(r.status == 5);
  CHECK(contains(r.err, "cannot create output directory"));
  const RunResult v = run_cli("--version");
  CHECK(v.status == 0);
  CHECK(v.out.rfind("cutflow ", 0) == 0);
}

TEST_CASE("batch: OUT inside an input directory is never searched for inputs") {
  const std::string dir = fresh("batch_out_inside");
  write(dir + "/a.obj", slurp(spot()));
  const std::string cmd = "batch " + shell_quote(dir) + " -o " + shell_quote(dir + "/out") +
                          " --iters 0 --no-flatten --quiet";
  CHECK(run_cli(cmd).status == 0);
  CHECK(run_cli(cmd + " --force").status == 0);  // out/a.obj/cut_mesh.obj etc. are not inputs
  CHECK(statuses(dir + "/out/summary.jsonl").size() == 1);
}

TEST_CASE("batch: after kill -9 a rerun runs only the unfinished inputs") {
  const std::string dir = fresh("batch_kill9");
  fs::create_directories(dir + "/in");
  write(dir + "/in/a_garbage.obj", "not a mesh\n");  // finishes at once (refused)
  write(dir + "/in/b_spot.obj", slurp(spot()));      // runs until killed
  const std::string out = dir + "/out";
  const std::vector<std::string> args = {"batch",      dir + "/in", "-o",          out,
                                         "-j",         "1",         "--iters",     "100000",
                                         "--stop-tol", "0",         "--no-flatten"};
  const pid_t pid = spawn_cli(args);
  for (int k = 0; k < 200 && count_lines(slurp(out + "/summary.jsonl")) < 1; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // b_spot is running
  // A second batch on the same OUT is refused while the first runs.
  const RunResult second = run_cli("batch " + shell_quote(dir + "/in") + " -o " + shell_quote(out));
  CHECK(second.status == 5);
  CHECK(contains(second.err, "another cutflow batch"));
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  REQUIRE(count_lines(slurp(out + "/summary.jsonl")) == 1);
  // --timeout is a batch option: not part of the resume key.
  std::string cmd = "batch " + shell_quote(dir + "/in") + " -o " + shell_quote(out) +
                    " -j 1 --iters 100000 --stop-tol 0 --no-flatten --timeout 1";
  const RunResult r = run_cli(cmd);
  CAPTURE(r.err);
  CHECK(contains(r.err, "a_garbage.obj  (done before)"));
  CHECK(!contains(r.err, "b_spot.obj  (done before)"));
  const auto st = statuses(out + "/summary.jsonl");
  CHECK(st.size() == 2);
  CHECK(st.at(dir + "/in/b_spot.obj") == "timeout");
}

TEST_CASE("batch: an input over --memory-limit is recorded and the batch goes on") {
  const std::string dir = fresh("batch_memory");
  write(dir + "/garbage.obj", "v 0 0 0\n");
  // 0.05 GB of address space is far below what the flow maps (spot needs ~0.4 GB).
  const RunResult r =
      run_cli("batch " + shell_quote(spot()) + " " + shell_quote(dir + "/garbage.obj") + " -o " +
              shell_quote(dir + "/out") + " --memory-limit 0.05 --iters 1");
  CAPTURE(r.err);
  CHECK(r.status == 1);
  const auto st = statuses(dir + "/out/summary.jsonl");
  REQUIRE(st.size() == 2);
  CHECK((st.at(spot()) == "crashed" || st.at(spot()) == "failed"));
  CHECK(!contains(slurp(dir + "/out/summary.jsonl"), "\"reason\":\"\""));  // every line says why
}

// Issue 21: the children run at the flow's defaults, --remesh auto included, and the summary
// says per input whether it was remeshed (a poor triangulation) and into how many faces.
TEST_CASE("batch: the summary says which inputs the default --remesh auto remeshed") {
  const std::string dir = fresh("batch_remeshed");
  // A 40 x 1 x 1 box, two triangles per side: 8 of its 12 faces are slivers.
  std::string box;
  for (int k = 0; k < 8; ++k)
    box += "v " + std::to_string(40 * (k & 1)) + " " + std::to_string((k >> 1) & 1) + " " +
           std::to_string((k >> 2) & 1) + "\n";
  box +=
      "f 1 3 4\nf 1 4 2\nf 5 6 8\nf 5 8 7\nf 1 2 6\nf 1 6 5\nf 3 7 8\nf 3 8 4\nf 1 5 7\n"
      "f 1 7 3\nf 2 4 8\nf 2 8 6\n";
  write(dir + "/box.obj", box);
  const std::string out = dir + "/out";
  const RunResult r = run_cli("batch " + shell_quote(dir + "/box.obj") + " " + shell_quote(spot()) +
                              " -o " + shell_quote(out) + " -j 1 --iters 0 --no-flatten");
  CAPTURE(r.err);
  REQUIRE(r.status == 0);
  std::map<std::string, std::string> lines;
  std::istringstream in(slurp(out + "/summary.jsonl"));
  for (std::string line; std::getline(in, line);) lines[field(line, "input")] = line;
  REQUIRE(lines.size() == 2);
  const std::string& b = lines.at(dir + "/box.obj");
  CHECK(contains(b, "\"remeshed\":true,\"remeshed_faces\":"));
  CHECK(!contains(b, "\"remeshed_faces\":null"));
  CHECK(contains(lines.at(spot()), "\"remeshed\":false,\"remeshed_faces\":null"));
  CHECK(contains(r.err, "box.obj  (remeshed: "));  // the progress line
  const std::string csv = slurp(out + "/summary.csv");
  CHECK(contains(csv, ",true,"));
  CHECK(contains(csv, ",false,\n"));
}
