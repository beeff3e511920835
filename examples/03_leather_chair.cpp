// Example 03: leather chair panels in the style of Fig. 2, with the Hencky energy, which models
// the strain of a slightly extensible material. The furniture mesh is cut and flattened into
// true-scale panels with seam labels, ready to cut from a hide.
// usage: 03_leather_chair MESH [OUTDIR]   (for example ../shared/meshes/oak_chair.obj; default
// OUTDIR chair_out)

#include "example_args.h"

#include "cutflow/flatten/flatten_cut.h"
#include "cutflow/flatten/write_pattern.h"
#include "cutflow/flow/initialize.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"

#include <cstdio>
#include <filesystem>

using namespace cutflow;

int main(int argc, char** argv) {
  const char* usage =
      "03_leather_chair MESH [OUTDIR]   (e.g. ../shared/meshes/oak_chair.obj; default OUTDIR "
      "chair_out)";
  check_example_args(argc, argv, 2, usage);
  if (argc < 2) {
    std::fprintf(stderr, "03_leather_chair: missing MESH\nusage: %s\n", usage);
    return 2;
  }
  const std::string path = argv[1];
  const std::filesystem::path out = argc > 2 ? argv[2] : "chair_out";
  try {
    const LoadResult loaded = load_mesh(path);  // repairs are listed in loaded.report
    const TriangleMesh tm = to_triangle_mesh(loaded.mesh);
    std::printf("%s: %d vertices, %d faces, %d components, %ld repairs\n", path.c_str(),
                tm.num_vertices(), tm.num_faces(), loaded.report.components,
                loaded.report.total_repairs());

    CutFlowOptions options;
    options.energy = DistortionEnergy::Hencky;
    options.length_weight = default_length_weight(options.energy);
    options.max_iterations = 60;
    MultiRegionFlow flow(tm, two_region_level_sets(initial_level_set(tm, "")),
                         two_region_descent(options));
    const StopReason stop = flow.run();
    const auto& first = flow.history().front();
    const auto& last = flow.history().back();
    std::printf("%s after %d iterations: Hencky %.5f -> %.5f, seam %.3f -> %.3f\n",
                to_string(stop).c_str(), last.iter, first.E_hencky, last.E_hencky, first.cut_length,
                last.cut_length);

    CutMesh cut = two_region_cut_mesh(flow.cut());
    cut.tm = flow.cut_mesh_input_units();  // flatten at true scale
    const FlattenResult flat = flatten_cut(cut);
    PatternSvgOptions svg;
    svg.mm_per_unit = 10;     // the model is in centimetres
    svg.seam_allowance = 10;  // 1 cm of allowance around every panel
    std::filesystem::create_directories(out);
    write_pattern_svg((out / "panels.svg").string(), flat, svg);
    write_pattern_obj((out / "panels.obj").string(), flat, cut.tm);
    std::printf("%zu panels, area distortion %.4f, flipped %d -> %s\n", flat.charts.size(),
                flat.metrics.area_distortion_mean_abs_log, flat.metrics.flipped_triangles,
                (out / "panels.svg").string().c_str());
    // Self-check: the flow lowered the energy it optimizes.
    return last.E_total < first.E_total ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
