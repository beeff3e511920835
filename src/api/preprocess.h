#pragma once
// Internal to src/api (not installed): the pipeline's first stage -- load with repairs, the input's
// quality, the --remesh auto decision, remeshing / curvature refinement and their report.json
// parts (input.quality, input.remesh_decision, input.remeshed) -- and the helpers src/api shares.

#include "cutflow/cutflow.h"

#include <string>

namespace cutflow::api {

/// "cutflow: LINE" on stderr unless Options::verbose is false (the CLI's --quiet).
void say(const Options& o, const std::string& line);
/// \throws ArgumentError "FIELD (FLAG) RULE" unless `ok`.
void check(bool ok, const char* field, const char* flag, const char* rule);
/// Options::density names a file (one weight per input vertex).
bool uses_density_file(const Options& o);

/// validate()'s part for Options::preprocessing and what cannot be combined with it.
void validate_preprocessing(const Options& o);

/// Loads with repairs (recorded in Result::input) and returns the loaded mesh.
Mesh load_input(Result& result, const std::string& path);
Mesh load_input(Result& result, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

/// Result::quality_json and input_warnings: assess_mesh_quality of the loaded mesh (the
/// warnings go to stderr in preprocess(), which replaces "consider --remesh" by what it did).
void record_input_quality(const Mesh& mesh, Result& result);

/// --remesh auto (the default) remeshes adaptively when more than this fraction of the faces are
/// slivers (aspect ratio > 20, assess_mesh_quality).
inline constexpr double kAutoSliverFraction = 0.01;

/// --remesh auto's decision on a loaded mesh, from its quality alone (no remeshing, so cheap):
/// remesh when over kAutoSliverFraction of the faces are slivers, unless labels: or a density
/// file name the input's vertices.
struct AutoRemeshDecision {
  bool remesh = false;
  bool names_input_vertices = false;  ///< labels: or --density FILE: never remeshed
  long slivers = 0, faces = 0;
  double sliver_fraction = 0;
  std::string reason;  ///< e.g. "not remeshed: 0 of 5856 faces (0.00%) are slivers ..."
  std::string json;    ///< report.json input.remesh_decision
};
AutoRemeshDecision decide_auto_remesh(const TriangleMesh& tm, const Options& options);

/// Preprocessing of the triangulation before the flow (paper Sec. 6.1, Options::preprocessing):
/// the surface the flow and every output then use. Fills Result::remesh_decision_json and
/// preprocessing_json.
TriangleMesh preprocess(const Mesh& mesh, Result& result);

}  // namespace cutflow::api
