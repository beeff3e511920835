// Robustness of `cutflow flow` on the real meshes of ../shared/meshes (issue 7): every mesh
// either runs to a valid report (exit 0) or is refused as invalid input (exit 3) with a reason
// listed below. Also: determinism of the outputs (across runs and BLAS/OpenMP thread counts) and
// malformed inputs through `flow`.
//
// Runs the built CLI as a subprocess (`timeout` guards against hangs). The meshes above ~150k
// faces are in a separate test case skipped by default (benchmark-length run); run it with
//   cutflow_tests -tc='*benchmark-length*' --no-skip

#include <doctest/doctest.h>

#include "support/test_paths.h"

#include "support/cli_runner.h"
#include "support/obj_uv_check.h"

#include "cutflow/core/errors.h"
#include "cutflow/cutflow.h"
#include "cutflow/mesh/mesh_conversion.h"
// Internal to src/api (not installed), reached through the test include directory.
#include "../src/api/preprocess.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using cutflow::test::shell_quote;
using cutflow::test::slurp;

namespace {

struct FlowRun {
  int status = -1;  ///< exit code; 128+N for signal N (through the shell); 124 on timeout
  double seconds = 0;
  std::string err;
};

fs::path scratch_root() {
  const fs::path dir =
      fs::temp_directory_path() / ("cutflow_flow_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir;
}

std::string mesh_path(const std::string& name) { return cutflow::test::shared_mesh(name); }

/// Runs `[env] cutflow flow MESH --quiet -o OUTDIR <extra>` under `timeout`.
FlowRun run_flow(const std::string& mesh, const fs::path& outdir, const std::string& extra,
                 const std::string& env = "", int timeout_seconds = 900) {
  fs::remove_all(outdir);
  const fs::path err = outdir.string() + ".stderr";
  const std::string cmd = "env " + env + " timeout -k 5 " + std::to_string(timeout_seconds) + " " +
                          shell_quote(CUTFLOW_CLI_PATH) + " flow " + shell_quote(mesh) +
                          " --quiet -o " + shell_quote(outdir.string()) + " " + extra +
                          " >/dev/null 2>" + shell_quote(err.string());
  const auto t0 = std::chrono::steady_clock::now();
  const int raw = std::system(cmd.c_str());
  FlowRun r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (raw != -1 && WIFEXITED(raw)) r.status = WEXITSTATUS(raw);
  if (raw != -1 && WIFSIGNALED(raw)) r.status = 128 + WTERMSIG(raw);
  r.err = slurp(fs::path(err).string());
  return r;
}

/// The text between `"key":` and the matching close of the array/object that follows.
std::string json_member(const std::string& json, const std::string& key) {
  const std::string tag = "\"" + key + "\":";
  const std::size_t at = json.find(tag);
  if (at == std::string::npos) return {};
  std::size_t i = at + tag.size();
  if (i >= json.size() || (json[i] != '[' && json[i] != '{')) {
    const std::size_t end = json.find_first_of(",}", i);
    return json.substr(i, end - i);
  }
  int depth = 0;
  bool in_string = false;
  for (std::size_t k = i; k < json.size(); ++k) {
    const char c = json[k];
    if (in_string) {
      if (c == '\\')
        ++k;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"')
      in_string = true;
    else if (c == '[' || c == '{')
      ++depth;
    else if ((c == ']' || c == '}') && --depth == 0)
      return json.substr(i, k - i + 1);
  }
  return {};
}

std::size_t count_of(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

/// A successful run: status ok, or warning (a degraded output, said so), `iterations` entries
/// (fewer only for an expected early stop), finite energies, all four outputs.
void check_ok_report(const fs::path& outdir, int iterations, const std::string& early_stop = "") {
  const std::string report = slurp((outdir / "report.json").string());
  REQUIRE(!report.empty());
  const std::string status = json_member(report, "status");
  CHECK((status == "\"ok\"" || status == "\"warning\""));
  const std::string iters = json_member(report, "iterations");
  const int records = static_cast<int>(count_of(iters, "{\"iter\":"));
  if (early_stop.empty()) {
    CHECK(records == iterations);
    CHECK(json_member(report, "stop_reason") == "\"max_iterations\"");
  } else {
    CHECK(records >= 1);
    CHECK(records <= iterations);
    CHECK(json_member(report, "stop_reason") == "\"" + early_stop + "\"");
  }
  const std::string final_record = json_member(report, "final");
  CHECK(final_record.rfind("{\"iter\":", 0) == 0);
  // Non-finite doubles are written as null by JsonWriter; "nan" guards against a raw printf.
  for (const std::string& part : {iters, final_record}) {
    CHECK(part.find("null") == std::string::npos);
    CHECK(part.find("nan") == std::string::npos);
    CHECK(part.find("inf") == std::string::npos);
  }
  for (const char* file : {"cut.obj", "cut_mesh.obj", "fields.ply"}) {
    CAPTURE(file);
    CHECK(fs::exists(outdir / file));
    CHECK(fs::file_size(outdir / file) > 0);
  }
}

/// A refused input: exit 3, one stderr line, report.json with status "error" and the message.
void check_refused_report(const FlowRun& r, const fs::path& outdir) {
  CAPTURE(r.err);
  CHECK(r.status == 3);
  CHECK(r.err.rfind("cutflow: error: ", 0) == 0);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  const std::string report = slurp((outdir / "report.json").string());
  REQUIRE(!report.empty());
  CHECK(json_member(report, "status") == "\"error\"");
  CHECK(json_member(report, "error").size() > 2);
}

/// Meshes the loader rightly refuses (exit 3), with the reason; the stderr line must contain
/// the given fragment.
struct Refusal {
  std::string reason;
  std::string message_fragment;
};
const std::map<std::string, Refusal>& unrepairable_meshes() {
  static const std::map<std::string, Refusal> m = {
      {"moebius.obj",
       {"non-orientable surface: no consistent orientation exists", "non-orientable"}},
  };
  return m;
}

/// Meshes on which the flow legitimately stops early, with the stop reason and why.
struct EarlyStop {
  std::string stop_reason;
  std::string why;
};
const std::map<std::string, EarlyStop>& early_stopping_meshes() {
  // pig.stl (17 components after repair) used to lose its only cut, on a small component, in one
  // step, until the init cut every component with its own plane.
  static const std::map<std::string, EarlyStop> m = {
      {"degtri_sliding.off",
       {"cut_vanished",
        "4 faces after repair, an open disk: the default init's regions (one a "
        "vertex on 8 vertices) leave no cut, and it is flattened whole"}}};
  return m;
}

/// Meshes above ~150k faces: minutes per run, so only in the skipped benchmark-length case.
const std::set<std::string>& benchmark_length_meshes() {
  static const std::set<std::string> s = {"ultimaker_robot_support.stl", "motorbike.obj"};
  return s;
}

/// The shared meshes --remesh auto (the default) remeshes: more than 1% of their faces are
/// slivers (aspect ratio > 20). CAD exports and a few decimated scans.
const std::set<std::string>& poorly_triangulated_meshes() {
  static const std::set<std::string> s = {"artdemo_nonmanifold.obj",       // 1.08% slivers
                                          "chair.off",                     // 17.0%
                                          "hand_yaron_f10000.obj",         // 1.06%
                                          "oak_chair.obj",                 // 16.9%
                                          "optcuts_48_zero_area.obj",      // 3.42%
                                          "peterbilt_truck.obj",           // 13.6%
                                          "spider.obj",                    // 11.7%
                                          "truck.obj",                     // 5.01%
                                          "ultimaker_robot_support.stl"};  // 1.35%
  return s;
}

/// Run in a case of their own: peterbilt_truck (113k faces, 13.6% slivers) is remeshed at the
/// defaults (--remesh auto), which makes it the longest run below 150k faces (5 iterations:
/// 306 s at 86a80f1 with 140 s of remeshing, 490 s of ctest on a loaded 2-core machine at
/// b910d16; 37 s with --remesh none).
const std::set<std::string>& own_case_meshes() {
  static const std::set<std::string> s = {"peterbilt_truck.obj"};
  return s;
}

std::vector<std::string> shared_meshes() {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(cutflow::test::shared_mesh_dir()))
    if (entry.is_regular_file() && entry.path().filename() != "MANIFEST.md")
      names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

/// Runs `flow NAME --iters ITERS --length 1` at the other defaults (--remesh auto included);
/// `remeshed`: the report must also say the flow ran on a remeshed surface, outputs on the input.
void check_mesh(const std::string& name, int iters, bool remeshed = false) {
  CAPTURE(name);
  const fs::path outdir = scratch_root() / name;
  // The old default's fixed weight (Dirichlet, 1): this checks robustness over every mesh, not
  // the distortion target's search (which runs several stages, issue 15).
  const FlowRun r =
      run_flow(mesh_path(name), outdir, "--iters " + std::to_string(iters) + " --length 1");
  CAPTURE(r.status);
  CAPTURE(r.err);
  MESSAGE(name << ": exit " << r.status << ", " << r.seconds << " s");
  const auto refused = unrepairable_meshes().find(name);
  if (refused != unrepairable_meshes().end()) {
    CAPTURE(refused->second.reason);
    check_refused_report(r, outdir);
    CHECK(r.err.find(refused->second.message_fragment) != std::string::npos);
  } else {
    REQUIRE(r.status == 0);
    const auto early = early_stopping_meshes().find(name);
    // The initial evaluation + one per step.
    check_ok_report(outdir, iters + 1,
                    early == early_stopping_meshes().end() ? "" : early->second.stop_reason);
    if (remeshed) {
      const std::string report = slurp((outdir / "report.json").string());
      CHECK(report.find("\"remesh_decision\":{\"mode\":\"auto\",\"remeshed\":true") !=
            std::string::npos);
      CHECK(json_member(report, "output_on") == "\"input\"");
      // Issue 21: every face of the user's mesh flattened, none with a UV area <= 0 as read.
      const cutflow::test::ObjUvCounts uv =
          cutflow::test::obj_uv_counts((outdir / "cut_mesh.obj").string());
      CHECK(uv.faces > 0);
      CHECK(uv.faces_without_uv == 0);
      CHECK(uv.nonpositive_uv == 0);
    }
  }
  fs::remove_all(outdir);
}

/// The given output files, and report.json with every "seconds"/"total_seconds" value blanked.
std::map<std::string, std::string> outputs_for_comparison(const fs::path& outdir) {
  std::map<std::string, std::string> files;
  for (const char* f : {"cut.obj", "cut_mesh.obj", "fields.ply"})
    files[f] = slurp((outdir / f).string());
  std::string report = slurp((outdir / "report.json").string());
  // Timings: "seconds":X, "total_seconds":X and the per-stage timings inside "stages":{...}.
  std::string stripped;
  for (std::size_t i = 0; i < report.size();) {
    const std::size_t stages = report.find("\"stages\":{", i);
    const std::size_t secs = std::min(report.find("seconds\":", i), stages);
    if (secs == std::string::npos) {
      stripped += report.substr(i);
      break;
    }
    if (secs == stages) {
      const std::size_t close = report.find('}', stages);
      stripped += report.substr(i, stages - i) + "\"stages\":{}";
      i = close + 1;
    } else {
      const std::size_t value = secs + 9;
      const std::size_t end = report.find_first_of(",}", value);
      stripped += report.substr(i, value - i) + "_";
      i = end;
    }
  }
  files["report.json"] = stripped;
  return files;
}

void check_same_outputs(const fs::path& a, const fs::path& b) {
  const auto fa = outputs_for_comparison(a), fb = outputs_for_comparison(b);
  for (const auto& [name, bytes] : fa) {
    CAPTURE(name);
    CHECK(!bytes.empty());
    const std::string& other = fb.at(name);
    if (bytes == other) continue;
    // Show only where they first differ (the files are large).
    const auto diff = std::mismatch(bytes.begin(), bytes.end(), other.begin(), other.end());
    const std::size_t at = static_cast<std::size_t>(diff.first - bytes.begin());
    const std::size_t from = at > 60 ? at - 60 : 0;
    FAIL_CHECK(name << " differs at byte " << at << ": '" << bytes.substr(from, 120) << "' vs '"
                    << other.substr(from, 120) << "'");
  }
}

std::string write_scratch(const std::string& name, const std::string& bytes) {
  const fs::path path = scratch_root() / name;
  std::ofstream(path, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path.string();
}

}  // namespace

TEST_CASE("cli flow: every shared mesh below ~150k faces runs 5 iterations or is refused" *
          doctest::test_suite("slow")) {
  const std::vector<std::string> names = shared_meshes();
  REQUIRE(names.size() >= 40);
  for (const std::string& name : names) {
    if (benchmark_length_meshes().count(name) || own_case_meshes().count(name)) continue;
    SUBCASE(name.c_str()) { check_mesh(name, 5, poorly_triangulated_meshes().count(name) == 1); }
  }
  fs::remove_all(scratch_root());
}

// At the defaults the flow runs on the remeshed surface and the outputs go back onto the input.
TEST_CASE("cli flow: peterbilt_truck is remeshed at the defaults and runs 5 iterations" *
          doctest::test_suite("slow")) {
  for (const std::string& name : own_case_meshes()) {
    SUBCASE(name.c_str()) { check_mesh(name, 5, /*remeshed=*/true); }
  }
  fs::remove_all(scratch_root());
}

// The largest meshes (ultimaker 188k faces, motorbike 332k) take about a minute each on 2 cores.
TEST_CASE("cli flow: the largest shared meshes (>150k faces) run 5 iterations" *
          doctest::test_suite("slow")) {
  for (const std::string& name : benchmark_length_meshes()) {
    SUBCASE(name.c_str()) { check_mesh(name, 5, poorly_triangulated_meshes().count(name) == 1); }
  }
  fs::remove_all(scratch_root());
}

// Issue 21: "clean meshes stay untouched: spot, bunny and armadillo of the shared set must not
// be remeshed". The decision at the defaults, without remeshing or a flow (the loader and the
// quality measures only): every clean shared mesh is left as it is, the poor ones are remeshed.
TEST_CASE("remesh auto at the defaults: the clean shared meshes are left as they are" *
          doctest::test_suite("slow")) {
  const cutflow::Options defaults;
  REQUIRE(defaults.preprocessing.remesh == "auto");
  const std::vector<std::string> names = shared_meshes();
  REQUIRE(names.size() >= 40);
  for (const std::string& name : {"spot.obj", "bunny_watertight.obj", "armadillo.obj"})
    REQUIRE(!poorly_triangulated_meshes().count(name));
  int remeshed = 0;
  for (const std::string& name : names) {
    CAPTURE(name);
    cutflow::LoadResult loaded;
    try {
      loaded = cutflow::load_mesh(mesh_path(name));
    } catch (const cutflow::Error&) {
      CHECK(unrepairable_meshes().count(name) == 1);  // moebius: refused before any remeshing
      continue;
    }
    const cutflow::api::AutoRemeshDecision d =
        cutflow::api::decide_auto_remesh(cutflow::to_triangle_mesh(loaded.mesh), defaults);
    CAPTURE(d.reason);
    CHECK(d.remesh == (poorly_triangulated_meshes().count(name) == 1));
    remeshed += d.remesh ? 1 : 0;
  }
  CHECK(remeshed == static_cast<int>(poorly_triangulated_meshes().size()));
}

/// Runs `flow MESH opts` under each environment and checks every run matches the first.
void check_deterministic(const std::string& name, const std::string& opts,
                         const std::vector<std::string>& envs) {
  CAPTURE(name);
  const fs::path root = scratch_root();
  const fs::path first = root / ("det_" + name + "_0");
  REQUIRE(run_flow(mesh_path(name), first, opts, envs.at(0)).status == 0);
  for (std::size_t k = 1; k < envs.size(); ++k) {
    CAPTURE(envs[k]);
    const fs::path other = root / ("det_" + name + "_" + std::to_string(k));
    REQUIRE(run_flow(mesh_path(name), other, opts, envs[k]).status == 0);
    check_same_outputs(first, other);
    fs::remove_all(other);
  }
  fs::remove_all(first);
}

TEST_CASE("cli flow: two runs with the same input and options give identical outputs" *
          doctest::test_suite("slow")) {
  // spot: clean; spider: repaired (merged vertices, removed faces, reoriented) and, at the
  // defaults, remeshed (11.7% slivers: 1,312 -> 26k faces) with its outputs carried back.
  for (const std::string name : {"spot.obj", "spider.obj"})
    check_deterministic(
        name, "--iters 5 --length 1",
        {"OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1", "OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1"});
}

TEST_CASE("cli flow: outputs do not depend on OpenMP thread counts" * doctest::test_suite("slow")) {
  for (const std::string name : {"spot.obj", "bunny_watertight.obj"})
    check_deterministic(
        name, "--iters 2 --length 1",
        {"OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1", "OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=2"});
}

// On meshes large enough for CHOLMOD's supernodal path to call BLAS (bunny_watertight, 70k faces)
// a multithreaded OpenBLAS changed the last digits; the solver now pins OpenBLAS to one thread.
TEST_CASE("cli flow: outputs do not depend on OpenBLAS thread counts" *
          doctest::test_suite("slow")) {
  for (const std::string name : {"spot.obj", "bunny_watertight.obj"})
    check_deterministic(
        name, "--iters 2 --length 1",
        {"OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1", "OPENBLAS_NUM_THREADS=2 OMP_NUM_THREADS=1",
         "OPENBLAS_NUM_THREADS=2 OMP_NUM_THREADS=2"});
}

TEST_CASE("cli flow: malformed inputs exit 3 and leave report.json with status error") {
  const std::string v3 = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  std::string truncated_stl(80, ' ');
  const std::uint32_t n = 5856;
  truncated_stl.append(reinterpret_cast<const char*>(&n), 4);  // little-endian host
  truncated_stl.append(100, '\0');
  std::mt19937 rng(11);
  std::string noise(4096, '\0');
  for (char& c : noise) c = static_cast<char>(rng() & 0xff);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"trunc.stl", truncated_stl},
      {"nan.obj", v3 + "v nan 0 0\nf 1 2 4\nf 1 2 3\n"},
      {"inf.off", "OFF\n3 1 0\n0 0 0\ninf 0 0\n0 1 0\n3 0 1 2\n"},
      {"lying.off", "OFF\n1000 1000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"},
      {"lying.ply",
       "ply\nformat ascii 1.0\nelement vertex 30\nproperty float x\nproperty float y\n"
       "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
       "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"},
      {"random.obj", noise},
      {"random.ply", noise},
      {"empty.obj", ""},
      {"no_faces.obj", v3},
  };
  for (const auto& [name, bytes] : cases) {
    CAPTURE(name);
    const std::string path = write_scratch(name, bytes);
    const fs::path outdir = scratch_root() / ("out_" + name);
    const FlowRun r = run_flow(path, outdir, "--iters 2 --length 1", "", 60);
    check_refused_report(r, outdir);
    CHECK(r.err.find(path) != std::string::npos);
    CHECK(!fs::exists(outdir / "cut.obj"));
  }
  fs::remove_all(scratch_root());
}
