// Foundation benchmark (Performance): load + repair, then the symbolic analysis and the numeric
// factorization of the regularised Laplacian L + (1e-8 / mean(𝒜_f))·W_V with CHOLMOD and with
// Eigen's SimplicialLDLT, on the large shared meshes. Prints one JSON array, one object per mesh.
//
// Why 1e-8 / mean(𝒜_f) and not 1e-8·mean(𝒜_f): L is dimensionless while W_V carries an area, so
// only a shift divided by an area is scale invariant. With it the diagonal shift is ~1e-8 of L's
// diagonal on every mesh; 1e-8·mean(𝒜_f)·W_V is ~1e-18 of it on a unit-size 100k-face mesh,
// below rounding, and CHOLMOD (rightly) reports those matrices as not positive definite.
//
// Usage: bench_foundation [mesh_dir] [repetitions]
//   mesh_dir defaults to ../shared/meshes (relative to the repository root as cwd).

#include "cutflow/core/errors.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"
#include "cutflow/solve/linear_solver.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string json_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

struct Timing {
  double analyze = 0;    // best of the repetitions, seconds
  double factorize = 0;  // best of the repetitions, seconds
  double residual = 0;   // relative residual of one solve, as a sanity check
};

// Best-of-`reps` timings: the minimum is the least noisy estimate on a shared machine.
Timing time_backend(cutflow::SolverBackend backend, const cutflow::SparseMatrix& A, int reps) {
  Timing t{1e300, 1e300, 0};
  for (int r = 0; r < reps; ++r) {
    cutflow::PositiveDefiniteSolver solver(backend);
    solver.set_context("bench_foundation");
    auto t0 = Clock::now();
    solver.analyze(A);
    t.analyze = std::min(t.analyze, seconds_since(t0));
    t0 = Clock::now();
    solver.factorize(A);
    t.factorize = std::min(t.factorize, seconds_since(t0));
    if (r == 0) {
      const Eigen::VectorXd b = Eigen::VectorXd::Ones(A.rows());
      t.residual = (A * solver.solve(b) - b).norm() / b.norm();
    }
  }
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : "../shared/meshes";
  const int reps = argc > 2 ? std::max(1, std::atoi(argv[2])) : 3;
  const std::vector<std::string> files = {"dragon_100k.ply", "ship_DTC.stl.gz", "kitten.obj",
                                          "armadillo.obj", "bunny_watertight.obj"};
  std::cout << "[\n";
  for (size_t k = 0; k < files.size(); ++k) {
    std::ostringstream js;
    js.precision(6);
    js << "  {\"mesh\": \"" << files[k] << "\"";
    try {
      auto t0 = Clock::now();
      const cutflow::LoadResult loaded = cutflow::load_mesh(dir + "/" + files[k]);
      const cutflow::TriangleMesh tm = cutflow::to_triangle_mesh(loaded.mesh);
      const double load_seconds = seconds_since(t0);

      t0 = Clock::now();
      const cutflow::SparseMatrix L = cutflow::cotan_laplacian(tm);
      const double mean_area = cutflow::face_areas(tm).mean();
      // L alone is singular (constants); the tiny mass shift makes it PD without changing the
      // pattern or, measurably, the cost of the factorization.
      const double shift = 1e-8 / mean_area;
      const cutflow::SparseMatrix A = L + shift * cutflow::vertex_mass_matrix(tm);
      const double assemble_seconds = seconds_since(t0);

      js << ", \"load_repair_seconds\": " << load_seconds << ", \"V\": " << tm.num_vertices()
         << ", \"F\": " << tm.num_faces() << ", \"repairs\": " << loaded.report.total_repairs()
         << ", \"nnz\": " << A.nonZeros() << ", \"mass_shift\": " << shift
         << ", \"assemble_seconds\": " << assemble_seconds;
      if (cutflow::PositiveDefiniteSolver::has_cholmod()) {
        const Timing c = time_backend(cutflow::SolverBackend::Cholmod, A, reps);
        js << ", \"cholmod_analyze_seconds\": " << c.analyze
           << ", \"cholmod_factorize_seconds\": " << c.factorize
           << ", \"cholmod_residual\": " << c.residual;
      } else {
        js << ", \"cholmod\": \"not built\"";
      }
      const Timing e = time_backend(cutflow::SolverBackend::EigenLDLT, A, reps);
      js << ", \"ldlt_analyze_seconds\": " << e.analyze
         << ", \"ldlt_factorize_seconds\": " << e.factorize
         << ", \"ldlt_residual\": " << e.residual;
    } catch (const std::exception& ex) {
      js << ", \"error\": \"" << json_escape(ex.what()) << "\"";
    }
    js << "}" << (k + 1 < files.size() ? "," : "") << "\n";
    std::cout << js.str() << std::flush;
  }
  std::cout << "]\n";
  return 0;
}
