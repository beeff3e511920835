// Benchmark of the flattening (issue 14): how much of a default `cutflow flow` run goes into
// flattening the cut, on the shared meshes.
//
// usage: bench_flatten [--preset old|current] [MESH ...]
//   --preset  old (default): the flags pinned to the defaults of sessions 1-4, `--energy
//             dirichlet`, a plane per component, `--length 1`, no --max-distortion, so the
//             numbers stay comparable whatever the CLI's defaults become; current: Options{}
//             as it is now (the CLI's defaults)
//   MESH  default: spot, hand, fertility, pig, male_body, hand_yaron and feline_half from
//         ../shared/meshes (run from the repository root)
// Each mesh runs cutflow::cut_file() with those Options (with --preset old: the two-region
// flow, 100 iterations, flattening on; no files are written) and prints one JSON object per
// line: mesh, faces, status, total_seconds (the whole run), flatten_seconds (flatten_cut())
// with its parts disk_seconds (cut_to_disk()) and chart_seconds (flattening the disks, splits
// included), flatten_fraction = flatten_seconds / total_seconds (target ≤ 0.2), charts,
// split_patches, fallbacks, mean_abs_log_area and charts_off (not Chart::as_predicted()).
// Each mesh runs twice, with "map" conformal (the default) and isometric (--map isometric; its
// isometric_seconds, part of chart_seconds, is isometric_map() over all charts, and
// symmetric_dirichlet the pattern's mean).

#include "cutflow/core/json_writer.h"
#include "cutflow/cutflow.h"

#include <iostream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  std::vector<std::string> meshes;
  std::string preset = "old";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--preset" && i + 1 < argc)
      preset = argv[++i];
    else
      meshes.push_back(a);
  }
  if (preset != "old" && preset != "current") {
    std::cerr << "bench_flatten: --preset must be old or current" << std::endl;
    return 2;
  }
  if (meshes.empty())
    for (const char* m : {"spot.obj", "hand.off", "fertility.off", "pig.stl",
                          "male_body_f10000.obj", "hand_yaron_f10000.obj", "feline_half.obj"})
      meshes.push_back(std::string("../shared/meshes/") + m);
  int failed = 0;
  for (const std::string& path : meshes)
    for (const char* map : {"conformal", "isometric"}) {
      cutflow::JsonWriter j;
      j.begin_object();
      j.field("mesh", path).field("map", std::string(map)).field("preset", preset);
      try {
        cutflow::Options options;
        if (preset == "old") {
          options.init = "";
          options.energy = "dirichlet";
          options.length_weight = 1.0;
          options.max_distortion.reset();
        }
        options.map = map;
        const cutflow::Result r = cutflow::cut_file(path, options);
        j.field("faces", static_cast<long>(r.surface.num_faces())).field("status", r.status);
        j.field("total_seconds", r.seconds);
        if (r.flattening) {
          const cutflow::FlattenResult& f = *r.flattening;
          int off = 0;
          for (const cutflow::Chart& c : f.charts) off += !c.as_predicted();
          j.field("flatten_seconds", f.seconds).field("disk_seconds", f.disk_seconds);
          j.field("chart_seconds", f.chart_seconds).field("isometric_seconds", f.isometric_seconds);
          j.field("flatten_fraction", r.seconds > 0 ? f.seconds / r.seconds : 0.0);
          j.field("charts", static_cast<long>(f.charts.size()))
              .field("split_patches", f.split_patches);
          j.field("fallbacks", f.fallbacks).field("charts_off", off);
          j.field("mean_abs_log_area", f.metrics.area_distortion_mean_abs_log);
          j.field("symmetric_dirichlet", f.metrics.symmetric_dirichlet_mean);
        }
      } catch (const std::exception& e) {
        j.field("error", std::string(e.what()));
        ++failed;
      }
      j.end_object();
      std::cout << j.str() << std::endl;
    }
  return failed == 0 ? 0 : 1;
}
