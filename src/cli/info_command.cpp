// cutflow info: load and repair a mesh, print its report. Errors propagate to main.cpp, which
// maps them to one stderr line and an exit code.

#include "cli_args.h"

#include "cutflow/core/errors.h"
#include "cutflow/mesh/load_mesh.h"

#include <iostream>

namespace cutflow::cli {

int run_info(const std::vector<std::string>& args) {
  const std::vector<CliOption> spec = {
      {"--json", "", "print the report as one JSON object"},
      {"--min-component-faces", "N", "remove components with fewer than N faces (default 0)"},
      {"--min-component-area", "FRACTION", "remove components below this fraction of the area"},
      {"--no-repair", "", "refuse any defect instead of repairing it"},
      {"--help", "", "show this help"},
  };
  const CliArgs a = parse_cli_args(args, spec);
  if (a.has("--help")) {
    std::cout << format_help("cutflow info MESH [options]",
                             "Loads MESH (OBJ, OFF, PLY, STL, optionally gzipped), repairs it and "
                             "prints what it found and did.",
                             spec);
    return 0;
  }
  if (a.positional.size() != 1)
    throw ArgumentError(a.positional.empty() ? "info: missing MESH argument (see --help)"
                                             : "info: expects one MESH argument, got " +
                                                   std::to_string(a.positional.size()));
  LoadOptions options;
  options.repair = !a.has("--no-repair");
  options.min_component_faces = a.get_int("--min-component-faces", 0);
  options.min_component_area_fraction = a.get_double("--min-component-area", 0.0);
  if (options.min_component_faces < 0)
    throw ArgumentError("--min-component-faces expects a non-negative integer");
  if (options.min_component_area_fraction < 0 || options.min_component_area_fraction >= 1)
    throw ArgumentError("--min-component-area expects a fraction in [0, 1)");

  const LoadResult loaded = load_mesh(a.positional.front(), options);
  if (a.has("--json"))
    std::cout << loaded.report.to_json() << "\n";
  else
    std::cout << loaded.report.to_text();
  return 0;
}

}  // namespace cutflow::cli
