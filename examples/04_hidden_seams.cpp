// Example 04: hiding the seams from a camera (paper Sec. 7.1, Fig. 11). The penalty
// η_i = w v_i n_i·E_i (v the ray-cast visibility from the camera, smoothed; w = hide_weight)
// keeps the seams where the camera does not see them. The same run without the penalty is the
// reference. Prints the cut length visible from the camera and the flattening's area distortion
// (mean |log area ratio|) of both runs. It reports the target (at most half the visible
// length, at no more than 1.3x the distortion), which spot misses narrowly today (51%), and exits
// non-zero when the hiding regresses: more than 60% visible, or above 1.3x the distortion.
// usage: 04_hidden_seams [MESH [OUTDIR]]   (default examples/data/spot.obj, OUTDIR hidden_out)

#include "example_args.h"

#include <cutflow/cutflow.h>
#include <cutflow/flow/visibility.h>

#include <cstdio>
#include <filesystem>
#include <string>

int main(int argc, char** argv) {
  const char* usage = "04_hidden_seams [MESH [OUTDIR]]   (default examples/data/spot.obj, OUTDIR hidden_out)";
  check_example_args(argc, argv, 2, usage);
  const std::string mesh = argc > 1 ? argv[1] : "examples/data/spot.obj";
  const std::filesystem::path out = argc > 2 ? argv[2] : "hidden_out";
  try {
    cutflow::Options opt;
    opt.energy = "dirichlet";
    opt.length_weight = 1;
    opt.max_iterations = 100;
    cutflow::Result plain = cutflow::cut_file(mesh, opt);
    cutflow::write_outputs(plain, (out / "plain").string());
    // A three-quarter view from 3 bounding radii away.
    const cutflow::TriangleMesh& tm = plain.surface;
    const Eigen::Vector3d c = tm.V.colwise().mean();
    const double radius = (tm.V.rowwise() - c.transpose()).rowwise().norm().maxCoeff();
    const Eigen::Vector3d camera = c + 3 * radius * Eigen::Vector3d(1, 0.4, 1).normalized();
    char spec[128];
    std::snprintf(spec, sizeof spec, "%.6g,%.6g,%.6g", camera.x(), camera.y(), camera.z());
    opt.hide_from = {spec};
    cutflow::Result hidden = cutflow::cut_file(mesh, opt);
    cutflow::write_outputs(hidden, (out / "hidden").string());
    const double v0 = cutflow::visible_length(tm, plain.cut_polylines, camera);
    const double v1 = cutflow::visible_length(tm, hidden.cut_polylines, camera);
    const double d0 = plain.flattening->metrics.area_distortion_mean_abs_log;
    const double d1 = hidden.flattening->metrics.area_distortion_mean_abs_log;
    std::printf("camera at %s (--hide-from %s)\n", spec, spec);
    std::printf("without penalty: visible cut %.4f of %.4f, mean |log area| %.4f\n", v0,
                plain.iterations.back().cut_length, d0);
    std::printf("hidden:          visible cut %.4f of %.4f (%.0f%% of the reference), mean |log "
                "area| %.4f (%.2fx)\n", v1, hidden.iterations.back().cut_length, 100 * v1 / v0, d1,
                d1 / d0);
    const bool target = v1 <= 0.5 * v0 && d1 <= 1.3 * d0;
    const bool ok = v1 <= 0.6 * v0 && d1 <= 1.3 * d0;
    std::printf("issue target visible <= 50%%, distortion <= 1.3x: %s\n", target ? "met" : "missed");
    std::printf("regression bound visible <= 60%%, distortion <= 1.3x: %s\n", ok ? "met" : "MISSED");
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
