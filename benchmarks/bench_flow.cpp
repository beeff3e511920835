// Benchmark of the cut flow: per-stage seconds, the per-iteration median, and — the yardstick —
// one numeric Cholesky factorization of the same mesh's cotan Laplacian in the same run.
// usage: bench_flow [--iters N] [MESH ...]   (default: a ladder of meshes from ../shared/meshes)
// Prints one JSON object per mesh on its own line.

#include "cutflow/core/json_writer.h"
#include "cutflow/flow/cut_flow.h"
#include "cutflow/flow/initialize.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"
#include "cutflow/solve/linear_solver.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <map>

using namespace cutflow;
using Clock = std::chrono::steady_clock;

static double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

static double peak_rss_mb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;
}

static double median(std::vector<double> x) {
  if (x.empty()) return 0;
  std::sort(x.begin(), x.end());
  return x[x.size() / 2];
}

int main(int argc, char** argv) {
  int iters = 10;
  std::vector<std::string> meshes;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--iters" && i + 1 < argc) iters = std::stoi(argv[++i]);
    else meshes.push_back(a);
  }
  if (meshes.empty())
    for (const char* name : {"spot.obj", "fertility.off", "bunny_watertight.obj", "armadillo.obj",
                             "kitten.obj"})
      meshes.push_back(std::string("../shared/meshes/") + name);

  for (const auto& path : meshes) {
    JsonWriter j;
    j.begin_object().field("mesh", path).field("iterations", iters);
    try {
      const TriangleMesh tm = to_triangle_mesh(load_mesh(path).mesh);
      j.field("vertices", tm.num_vertices()).field("faces", tm.num_faces());

      // Yardstick: analyze once, then time one numeric factorization of L + εW (PD).
      const SparseMatrix L = cotan_laplacian(tm);
      const SparseMatrix W = vertex_mass_matrix(tm);
      // A shift of 1e-8 relative to L's diagonal makes it definite without changing its cost.
      const double shift = 1e-8 * L.diagonal().mean() / W.diagonal().mean();
      const SparseMatrix A = L + shift * W;
      PositiveDefiniteSolver solver;
      auto t0 = Clock::now();
      solver.analyze(A);
      const double analyze = since(t0);
      t0 = Clock::now();
      solver.factorize(A);
      const double factor = since(t0);

      CutFlowOptions opt;
      opt.max_iterations = iters;
      opt.stop_window = 0;
      t0 = Clock::now();
      CutFlow flow(tm, initial_level_set(tm, ""), opt);
      const double setup = since(t0);
      flow.run();
      std::vector<double> per_iter;
      std::map<std::string, std::vector<double>> stages;
      for (const auto& r : flow.history()) {
        if (r.iter == 0) continue;  // the initial evaluation has no step
        per_iter.push_back(r.seconds);
        for (const auto& [name, sec] : r.stages) stages[name].push_back(sec);
      }
      const double med = median(per_iter);
      j.field("backend", solver.backend() == SolverBackend::Cholmod ? "cholmod" : "eigen_ldlt");
      j.field("analyze_seconds", analyze).field("factorization_seconds", factor);
      j.field("setup_seconds", setup).field("iteration_median_seconds", med);
      j.field("ratio_iteration_over_factorization", med / factor);
      j.key("stage_median_seconds").begin_object();
      for (const auto& [name, v] : stages) j.field(name, median(v));
      j.end_object();
      j.field("E_total_first", flow.history().front().E_total);
      j.field("E_total_last", flow.history().back().E_total);
    } catch (const std::exception& e) {
      j.field("error", e.what());
    }
    j.field("peak_rss_mb", peak_rss_mb());
    j.end_object();
    std::cout << j.str() << std::endl;
  }
  return 0;
}
