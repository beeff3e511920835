// Example 04: hiding the seams from a camera (paper Sec. 7.1, Fig. 11). The penalty
// η_i = W v_i n_i·E_i (v the ray-cast visibility from the camera, smoothed; W = hide_weight)
// keeps the seams where the camera does not see them. The same run without the penalty is the
// reference. Both run at the library's defaults (MODE defaults: normals:8, Hencky, the
// distortion target 0.1 with its alpha_L search, under which the weight is alpha_L + 0.003 eta),
// or with MODE fixed at a fixed length weight (plane-per-component, Dirichlet, --length 1, at
// most 300 iterations; the hidden run places its seams without the penalty first, then the
// penalized flow moves them out of view). Prints the cut length visible from the camera and the
// flattening's area distortion (mean |log area ratio|) of both runs and checks the issue's
// target: at most half the reference's visible length, at no more than 1.3x its distortion,
// and at the defaults the hidden run meets the distortion target too, status ok (exit 1 if
// missed). When the full penalty keeps D out of reach, the search relaxes it (a note). On spot:
// defaults 39% at 1.18x, D met (41% at 1.21x and 43% at 1.17x with the mesh scaled by
// 1 + 1e-12 and 1 + 2^-48), fixed 44% at 1.07x.
// usage: 04_hidden_seams [MESH [OUTDIR [MODE]]]   (default examples/data/spot.obj, OUTDIR
// hidden_out, MODE defaults)

#include "example_args.h"
#include "two_runs.h"

#include <cutflow/cutflow.h>
#include <cutflow/flow/visibility.h>

#include <cstdio>
#include <filesystem>
#include <string>

int main(int argc, char** argv) {
  const char* usage =
      "04_hidden_seams [MESH [OUTDIR [MODE]]]   (default examples/data/spot.obj, OUTDIR "
      "hidden_out; MODE defaults (the default) or fixed)";
  check_example_args(argc, argv, 3, usage);
  const std::string mesh = argc > 1 ? argv[1] : "examples/data/spot.obj";
  const std::filesystem::path out = argc > 2 ? argv[2] : "hidden_out";
  const std::string mode = argc > 3 ? argv[3] : "defaults";
  if (mode != "fixed" && mode != "defaults") {
    std::fprintf(stderr, "04_hidden_seams: MODE must be fixed or defaults, not '%s'\nusage: %s\n",
                 mode.c_str(), usage);
    return 2;
  }
  return run_example([&] {
    cutflow::Options opt;
    if (mode == "fixed") {
      opt.init = "plane-per-component";
      opt.energy = "dirichlet";
      opt.length_weight = 1;
      opt.max_iterations = 300;
    }
    // A three-quarter view from 3 bounding radii away, placed from the reference's surface.
    Eigen::Vector3d camera;
    std::string spec;
    const TwoRuns runs = run_without_and_with(
        mesh, opt,
        [&](cutflow::Options& o, const cutflow::Result& reference) {
          const cutflow::TriangleMesh& tm = reference.surface;
          const Eigen::Vector3d c = tm.V.colwise().mean();
          const double radius = (tm.V.rowwise() - c.transpose()).rowwise().norm().maxCoeff();
          camera = c + 3 * radius * Eigen::Vector3d(1, 0.4, 1).normalized();
          char buf[128];
          std::snprintf(buf, sizeof buf, "%.6g,%.6g,%.6g", camera.x(), camera.y(), camera.z());
          spec = buf;
          o.hide_from = {spec};
        },
        out, "plain", "hidden");
    const cutflow::Result &plain = runs.reference, &hidden = runs.controlled;
    const double v0 = cutflow::visible_length(plain.surface, plain.cut_polylines, camera);
    const double v1 = cutflow::visible_length(plain.surface, hidden.cut_polylines, camera);
    const double d0 = area_distortion(plain), d1 = area_distortion(hidden);
    std::printf("camera at %s (--hide-from %s, --hide-weight %g)\n", spec.c_str(), spec.c_str(),
                hidden.options.hide_weight);
    std::printf("without penalty: visible cut %.4f of %.4f, mean |log area| %.4f, %zu iterations\n",
                v0, plain.iterations.back().cut_length, d0, plain.iterations.size() - 1);
    std::printf(
        "hidden:          visible cut %.4f of %.4f (%.0f%% of the reference), mean |log "
        "area| %.4f (%.2fx), %zu iterations\n",
        v1, hidden.iterations.back().cut_length, 100 * v1 / v0, d1, d1 / d0,
        hidden.iterations.size() - 1);
    for (const std::string& n : hidden.notes)
      if (n.rfind("penalty: relaxed", 0) == 0) std::printf("  note: %s\n", n.c_str());
    for (const std::string& w : hidden.warnings) std::printf("  warning: %s\n", w.c_str());
    bool met = v1 <= 0.5 * v0 && d1 <= 1.3 * d0;
    if (hidden.options.max_distortion) {
      const double D = *hidden.options.max_distortion;
      std::printf("distortion target %g: hidden run %s, status %s\n", D, d1 <= D ? "met" : "missed",
                  hidden.status.c_str());
      met = met && d1 <= D && hidden.status == "ok";
    }
    return report_check(
        "target visible <= 50% of the reference's, distortion <= 1.3x (and D met, status ok)", met);
  });
}
