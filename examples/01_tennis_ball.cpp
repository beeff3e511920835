// Example 01: the tennis ball of Fig. 1. A sphere is cut along a slightly perturbed equator and
// flowed at three length weights; weaker length penalties give longer seams and lower distortion.
// usage: 01_tennis_ball [OUTDIR]   (writes OUTDIR/tennis_alpha_<w>/cut.obj and cut_mesh.obj)

#include "example_args.h"

#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/flow/write_outputs.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

using namespace cutflow;

TriangleMesh icosphere(int levels);  // examples/icosphere.cpp

int main(int argc, char** argv) {
  check_example_args(argc, argv, 1, "01_tennis_ball [OUTDIR]   (default tennis_ball_out)");
  const std::filesystem::path out = argc > 1 ? argv[1] : "tennis_ball_out";
  const TriangleMesh sphere = icosphere(5);
  // The equator, tilted by a small saddle so the symmetric critical point is left.
  const Eigen::VectorXd phi = sphere.V.col(2).array() - 0.05 * (sphere.V.col(0).array().square() -
                                                                sphere.V.col(1).array().square());
  for (double alpha : {2.0, 0.5, 0.2}) {
    CutFlowOptions options;
    options.length_weight = alpha;
    options.max_iterations = 150;
    MultiRegionFlow flow(sphere, two_region_level_sets(phi), two_region_descent(options));
    const StopReason stop = flow.run();
    const auto& first = flow.history().front();
    const auto& last = flow.history().back();
    std::printf("alpha %.2f: %s after %d iterations, E_D %.4f -> %.4f, cut length %.3f -> %.3f\n",
                alpha, to_string(stop).c_str(), last.iter, first.E_dirichlet, last.E_dirichlet,
                first.cut_length, last.cut_length);
    // Self-check: the flow must lower the total energy.
    if (!(last.E_total < first.E_total)) {
      std::fprintf(stderr, "error: E_total did not decrease\n");
      return 1;
    }
    char name[64];
    std::snprintf(name, sizeof name, "tennis_alpha_%.2f", alpha);
    std::filesystem::create_directories(out / name);
    const TriangleMesh positions = flow.cut_mesh_input_units();
    const CutMesh cut = two_region_cut_mesh(flow.cut());
    write_cut_polylines_obj((out / name / "cut.obj").string(), cut, positions);
    write_cut_mesh_obj((out / name / "cut_mesh.obj").string(), cut, positions);
  }
  return 0;
}
