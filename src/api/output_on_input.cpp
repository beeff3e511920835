// Options::output_on "input" (output_on_input.h): the final level set carried from the remeshed
// surface to the loaded input by closest point and barycentric interpolation (transfer_fields.h),
// and the cut extracted there.

#include "output_on_input.h"

#include "cutflow/core/json_writer.h"
#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/geometry/transfer_fields.h"

#include <chrono>
#include <cstdio>

namespace cutflow::api {

InputSurfaceCut cut_on_input(const TriangleMesh& input, const TriangleMesh& surface,
                             const Eigen::MatrixXd& phi, bool multi_region,
                             const TriangleMesh& flow_cut, const Eigen::VectorXd& flow_u,
                             const CutMeshOptions& cut_options) {
  const auto t0 = std::chrono::steady_clock::now();
  InputSurfaceCut out;
  const int n = input.num_vertices();
  FieldTransferStats phi_stats, u_stats;
  const Eigen::MatrixXd phi_in = transfer_vertex_fields(surface, phi, input.V, &phi_stats);
  if (multi_region) {
    const MultiCutMesh mc = extract_multi_cut_mesh(input, phi_in, cut_options);
    out.lines = cut_polylines(mc);
    out.cut = as_cut_mesh(mc);
    const std::vector<int> labels = region_labels(phi_in);
    out.fields.emplace_back("region", Eigen::Map<const Eigen::VectorXi>(labels.data(), n).cast<double>());
  } else {
    out.cut = extract_cut_mesh(input, phi_in.col(0), cut_options);
    out.lines = cut_polylines(out.cut);
    out.fields.emplace_back("phi", phi_in.col(0));
  }
  const bool with_u = flow_u.size() > 0 && flow_u.size() == flow_cut.num_vertices() && flow_cut.num_faces() > 0;
  if (with_u) {
    out.u = transfer_vertex_fields(flow_cut, flow_u, out.cut.tm.V, &u_stats).col(0);
    out.fields.emplace_back("u", out.u.head(n));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const long cut_vertices = out.cut.tm.num_vertices() - out.cut.num_parent_vertices;
  JsonWriter j;
  j.begin_object().field("from_vertices", static_cast<long>(surface.num_vertices()));
  j.field("from_faces", static_cast<long>(surface.num_faces()));
  j.field("vertices", static_cast<long>(n)).field("faces", static_cast<long>(input.num_faces()));
  j.field("cut_mesh_faces", static_cast<long>(out.cut.tm.num_faces())).field("cut_vertices", cut_vertices);
  j.field("max_distance", phi_stats.max_distance).field("mean_distance", phi_stats.mean_distance);
  j.field("u_transferred", with_u).field("seconds", seconds).end_object();
  out.json = j.str();
  char buf[240];
  std::snprintf(buf, sizeof buf, "output on the input: the level set carried from %d to %d vertices "
                "(closest point up to %.3g away), %ld cut vertices, %.2f s",
                surface.num_vertices(), n, phi_stats.max_distance, cut_vertices, seconds);
  out.summary = buf;
  return out;
}

}  // namespace cutflow::api
