// Example 07: a bandage (paper Sec. 7.2, Fig. 14). A one-sided patch grows from a small geodesic
// disk on a body towards a target area: only its inside is measured (the outside is free), so
// its outline adapts to the body and the flattened dressing stretches less than a round
// (geodesic) disk of the same area around the same point. The outputs hold only the patch: one
// panel in pattern.svg and report.html, its faces in cut_mesh.obj.
// Prints and checks the targets: one disk panel, 0 flipped triangles, area within 5% of
// the target, mean |log area| no higher than the geodesic disk's of the same area. Exit 1 when
// one is missed.
// usage: 07_bandage [MESH [OUTDIR]]   (default ../shared/meshes/male_body_f10000.obj, OUTDIR
// bandage_out; writes OUTDIR/bandage and OUTDIR/disk)

#include "example_args.h"

#include <cutflow/cutflow.h>
#include <cutflow/geometry/operators.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace {

const char* kCentre = "0.3,0.3,0";  // on the chest of male_body_f10000 (about 2 units tall)
const double kTargetArea = 0.1;     // input units²: a hand-sized dressing

std::string patch(double radius) {
  char spec[96];
  std::snprintf(spec, sizeof spec, "patch:%s,%.9g", kCentre, radius);
  return spec;
}

}  // namespace

int main(int argc, char** argv) {
  const char* usage =
      "07_bandage [MESH [OUTDIR]]   (default ../shared/meshes/male_body_f10000.obj, "
      "OUTDIR bandage_out)";
  check_example_args(argc, argv, 2, usage);
  const std::string mesh = argc > 1 ? argv[1] : "../shared/meshes/male_body_f10000.obj";
  const std::filesystem::path out = argc > 2 ? argv[2] : "bandage_out";
  try {
    // The bandage: from a geodesic disk of radius 0.15 (area ≈ 0.06), one-sided Hencky energy,
    // a light length weight, the area term at its default weight (30).
    cutflow::Options o;
    o.init = patch(0.15);
    o.one_sided = true;
    o.target_area = kTargetArea;
    o.energy = "hencky";
    o.length_weight = 0.01;
    o.max_iterations = 60;
    cutflow::Result r = cutflow::cut_file(mesh, o);
    cutflow::write_outputs(r, (out / "bandage").string());
    if (!r.flattening) throw std::runtime_error("the bandage was not flattened");
    const auto& m = r.flattening->metrics;
    const double area = cutflow::face_areas(r.cut.tm).sum();
    const double area_error = area / kTargetArea - 1;
    const bool disk = r.patch_json.find("\"is_disk\":true") != std::string::npos;
    std::printf(
        "bandage (--init %s --one-sided --target-area %g --energy hencky --length 0.01 "
        "--iters 60): %zu panel(s), disk %s, %d flipped, area %.4f (%+.1f%% of the "
        "target), mean |log area| %.4f, outline %.4f\n",
        o.init.c_str(), kTargetArea, r.flattening->charts.size(), disk ? "yes" : "NO",
        m.flipped_triangles, area, 100 * area_error, m.area_distortion_mean_abs_log,
        r.iterations.back().cut_length);

    // The reference: the geodesic disk around the same point with the bandage's area (radius by
    // bisection; no flow, the initial cut flattened as it is).
    cutflow::Options d = o;
    d.target_area.reset();
    d.max_iterations = 0;
    double lo = 0.1, hi = 0.4, disk_area = 0;
    cutflow::Result ref;
    for (int k = 0; k < 14; ++k) {
      const double R = 0.5 * (lo + hi);
      d.init = patch(R);
      ref = cutflow::cut_file(mesh, d);
      disk_area = cutflow::face_areas(ref.cut.tm).sum();
      (disk_area < area ? lo : hi) = R;
      if (std::abs(disk_area / area - 1) < 0.005) break;
    }
    cutflow::write_outputs(ref, (out / "disk").string());
    if (!ref.flattening) throw std::runtime_error("the geodesic disk was not flattened");
    const double disk_distortion = ref.flattening->metrics.area_distortion_mean_abs_log;
    std::printf(
        "geodesic disk (--init %s --one-sided --iters 0): area %.4f, mean |log area| %.4f\n",
        d.init.c_str(), disk_area, disk_distortion);

    const bool one_panel = r.flattening->charts.size() == 1 && disk && m.flipped_triangles == 0;
    const bool on_area = std::abs(area_error) <= 0.05;
    const bool low_distortion = m.area_distortion_mean_abs_log <= disk_distortion;
    std::printf("one disk panel, 0 flips: %s\n", one_panel ? "met" : "MISSED");
    std::printf("area within 5%% of the target: %s\n", on_area ? "met" : "MISSED");
    std::printf("mean |log area| <= the geodesic disk's (%.4f vs %.4f, %.0f%%): %s\n",
                m.area_distortion_mean_abs_log, disk_distortion,
                100 * m.area_distortion_mean_abs_log / disk_distortion,
                low_distortion ? "met" : "MISSED");
    return one_panel && on_area && low_distortion ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
