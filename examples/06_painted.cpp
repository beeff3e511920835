// Example 06: a painted seam penalty (paper Sec. 7.1). Half of the surface (x > 0) is painted
// with η = 50, written as a penalty file in the mesh's vertex order; the flow then keeps the
// seams out of it. The same run without the penalty is the reference. Both run at the library's
// defaults (MODE defaults: normals:8, Hencky, the distortion target 0.1 with its alpha_L search;
// the init's region boundaries in the painted half are merged away and the penalty is held at
// full weight, so D may be missed with a warning), or with MODE fixed at a fixed length weight
// (plane-per-component, Dirichlet, --length 1, at most 100 iterations). Prints the share of the
// cut's length in the painted half, both runs, and checks the target: the share falls
// to at most 30% of the reference's (exit 1 if missed). On spot: defaults 11% at 6.2x the
// reference's flattened distortion (0.518, D missed with a warning; 11% and 10% with the mesh
// scaled by 1 + 1e-12 and 1 + 2^-48; from normals:8 without the merge 47% at 3.7x), fixed 19%
// at 1.39x.
// usage: 06_painted [MESH.obj [OUTDIR [MODE]]]   (default examples/data/spot.obj, OUTDIR
// painted_out, MODE defaults)

#include "example_args.h"
#include "two_runs.h"

#include <cutflow/cutflow.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace {

// Length of the polylines on the side x > 0, and in all (segments split at the plane).
void share_in_half(const std::vector<Eigen::MatrixX3d>& lines, double& inside, double& total) {
  inside = total = 0;
  for (const auto& p : lines)
    for (Eigen::Index k = 0; k + 1 < p.rows(); ++k) {
      const double len = (p.row(k + 1) - p.row(k)).norm(), a = p(k, 0), b = p(k + 1, 0);
      total += len;
      if (a > 0 && b > 0)
        inside += len;
      else if (a > 0 || b > 0)
        inside += len * (a > 0 ? a / (a - b) : b / (b - a));
    }
}

}  // namespace

int main(int argc, char** argv) {
  const char* usage =
      "06_painted [MESH [OUTDIR [MODE]]]   (default examples/data/spot.obj, OUTDIR painted_out; "
      "MODE defaults (the default) or fixed)";
  check_example_args(argc, argv, 3, usage);
  const std::string mesh = argc > 1 ? argv[1] : "examples/data/spot.obj";
  const std::filesystem::path out = argc > 2 ? argv[2] : "painted_out";
  const std::string mode = argc > 3 ? argv[3] : "defaults";
  if (mode != "fixed" && mode != "defaults") {
    std::fprintf(stderr, "06_painted: MODE must be fixed or defaults, not '%s'\nusage: %s\n",
                 mode.c_str(), usage);
    return 2;
  }
  return run_example([&] {
    std::filesystem::create_directories(out);
    // The penalty file: one value per vertex of the OBJ file as stored (the loader's repairs
    // carry it over), 50 where x > 0.
    const std::string penalty = (out / "penalty.txt").string();
    {
      std::ifstream in(mesh);
      if (!in) throw std::runtime_error(mesh + ": cannot open");
      std::ofstream pf(penalty);
      for (std::string line; std::getline(in, line);)
        if (line.rfind("v ", 0) == 0) {
          double x = 0;
          std::sscanf(line.c_str() + 2, "%lf", &x);
          pf << (x > 0 ? 50 : 0) << "\n";
        }
    }
    cutflow::Options opt;
    if (mode == "fixed") {  // the two-region flow these numbers were first measured with
      opt.init = "plane-per-component";
      opt.energy = "dirichlet";
      opt.length_weight = 1;
      opt.max_iterations = 100;
    }
    const TwoRuns runs = run_without_and_with(
        mesh, opt, [&](cutflow::Options& o, const cutflow::Result&) { o.penalty = penalty; }, out,
        "plain", "painted");
    double in0 = 0, all0 = 0, in1 = 0, all1 = 0;
    share_in_half(runs.reference.cut_polylines, in0, all0);
    share_in_half(runs.controlled.cut_polylines, in1, all1);
    const double s0 = in0 / all0, s1 = in1 / all1;
    std::printf("without penalty: cut %.4f, share in x > 0 %.3f, mean |log area| %.4f\n", all0, s0,
                area_distortion(runs.reference));
    std::printf(
        "with eta = 50 on x > 0: cut %.4f, share in x > 0 %.3f (%.0f%% of the reference), "
        "mean |log area| %.4f (%.2fx), status %s\n",
        all1, s1, 100 * s1 / s0, area_distortion(runs.controlled),
        area_distortion(runs.controlled) / area_distortion(runs.reference),
        runs.controlled.status.c_str());
    for (const std::string& w : runs.controlled.warnings) std::printf("  warning: %s\n", w.c_str());
    return report_check("target share <= 30% of the reference's", s1 <= 0.3 * s0);
  });
}
