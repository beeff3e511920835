#pragma once
// Internal to src/api (not installed): Options::output_on "input" -- after remeshing, the final
// level set carried from the flow's surface back to the loaded input mesh, where the cut is
// extracted again (the same exact-predicate extraction) and then flattened and written.

#include "cutflow/cutflow.h"

#include <string>
#include <utility>
#include <vector>

namespace cutflow::api {

/// \brief The cut on the loaded input and what belongs to it.
struct InputSurfaceCut {
  /// The input, refined where its edges could not carry the transferred regions: its vertices
  /// first, in order, then the vertices added on its edges (the surface itself is unchanged).
  TriangleMesh surface;
  /// On `surface` (input units): vertices [0, #V_surface) are surface's, then the crossings (and
  /// triple points); face_parent gives the input face of every face.
  CutMesh cut;
  std::vector<std::vector<int>> lines;  ///< cut polylines (cut-mesh vertex indices)
  Eigen::VectorXd u;  ///< per cut-mesh vertex: the flow's u carried over; empty without
  std::vector<std::pair<std::string, Eigen::VectorXd>>
      fields;           ///< per vertex of `surface`: phi or region, u
  std::string json;     ///< report.json "output_transfer"
  std::string summary;  ///< one line for stderr
};

/// \param input the loaded mesh (after the loader's repairs)
/// \param surface the flow's (remeshed) surface, input units
/// \param phi #V_surface × 1 (two regions) or × N (N regions, the per-region level sets)
/// \param flow_cut the flow's cut mesh in input units, and flow_u its u per vertex (may be empty)
InputSurfaceCut cut_on_input(const TriangleMesh& input, const TriangleMesh& surface,
                             const Eigen::MatrixXd& phi, bool multi_region,
                             const TriangleMesh& flow_cut, const Eigen::VectorXd& flow_u,
                             const CutMeshOptions& cut_options = {});

/// \brief `json` (cut_on_input()'s "output_transfer" object) with the flattening's carried-UV
/// counts added: charts_carried_tried (a counterpart was found), charts_carried (took its UVs,
/// carry_uv.h), charts, and flow_flatten_seconds (the flow surface's flattening they came from).
std::string with_carried_uv(const std::string& json, int tried, int taken, size_t charts,
                            double flow_flatten_seconds);

}  // namespace cutflow::api
