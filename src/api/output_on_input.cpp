// Options::output_on "input" (output_on_input.h): the final level set carried from the remeshed
// surface to the loaded input by closest point and barycentric interpolation (transfer_fields.h),
// and the cut extracted there.

#include "output_on_input.h"

#include "cutflow/core/json_writer.h"
#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/geometry/transfer_fields.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace cutflow::api {

namespace {

// Region islands of at most kIsland input vertices that the transfer made: where the input is
// coarser than the remeshed surface, a region narrower than an input edge leaves single-vertex
// islands (chair.off: 45 single-vertex islands, 125 same-label patches on the input against 39 on
// the remeshed surface), each then a chart of its own. Each island takes its neighbours' most
// common label, by swapping the two columns of phi at its vertices (the argmin moves, the values
// stay). Returns the number of vertices relabelled.
long absorb_region_islands(const TriangleMesh& mesh, Eigen::MatrixXd& phi) {
  constexpr int kIsland = 3;
  const int n = mesh.num_vertices();
  std::vector<int> label = region_labels(phi);
  std::vector<std::vector<int>> adj(n);
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.F(f, k), b = mesh.F(f, (k + 1) % 3);
      adj[a].push_back(b);
      adj[b].push_back(a);
    }
  std::vector<int> seen(n, 0);
  long moved = 0;
  for (int s = 0; s < n; ++s) {
    if (seen[s]) continue;
    std::vector<int> island{s};
    seen[s] = 1;
    for (size_t i = 0; i < island.size(); ++i)
      for (int w : adj[island[i]])
        if (!seen[w] && label[w] == label[s]) {
          seen[w] = 1;
          island.push_back(w);
        }
    if (static_cast<int>(island.size()) > kIsland) continue;
    std::vector<int> votes(phi.cols(), 0);
    for (int v : island)
      for (int w : adj[v])
        if (label[w] != label[s]) ++votes[label[w]];
    const int to = static_cast<int>(std::max_element(votes.begin(), votes.end()) - votes.begin());
    if (votes[to] == 0) continue;  // a whole small component: kept
    for (int v : island) {
      std::swap(phi(v, label[s]), phi(v, to));
      label[v] = to;
      ++moved;
    }
  }
  return moved;
}

}  // namespace

InputSurfaceCut cut_on_input(const TriangleMesh& input, const TriangleMesh& surface,
                             const Eigen::MatrixXd& phi, bool multi_region,
                             const TriangleMesh& flow_cut, const Eigen::VectorXd& flow_u,
                             const CutMeshOptions& cut_options) {
  const auto t0 = std::chrono::steady_clock::now();
  InputSurfaceCut out;
  const int n = input.num_vertices();
  FieldTransferStats phi_stats, u_stats;
  Eigen::MatrixXd phi_in = transfer_vertex_fields(surface, phi, input.V, &phi_stats);
  long absorbed = 0;
  if (multi_region) {
    absorbed = absorb_region_islands(input, phi_in);
    const MultiCutMesh mc = extract_multi_cut_mesh(input, phi_in, cut_options);
    out.lines = cut_polylines(mc);
    out.cut = as_cut_mesh(mc);
    const std::vector<int> labels = region_labels(phi_in);
    out.fields.emplace_back("region",
                            Eigen::Map<const Eigen::VectorXi>(labels.data(), n).cast<double>());
  } else {
    out.cut = extract_cut_mesh(input, phi_in.col(0), cut_options);
    out.lines = cut_polylines(out.cut);
    out.fields.emplace_back("phi", phi_in.col(0));
  }
  const bool with_u =
      flow_u.size() > 0 && flow_u.size() == flow_cut.num_vertices() && flow_cut.num_faces() > 0;
  if (with_u) {
    out.u = transfer_vertex_fields(flow_cut, flow_u, out.cut.tm.V, &u_stats).col(0);
    out.fields.emplace_back("u", out.u.head(n));
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const long cut_vertices = out.cut.tm.num_vertices() - out.cut.num_parent_vertices;
  JsonWriter j;
  j.begin_object().field("from_vertices", static_cast<long>(surface.num_vertices()));
  j.field("from_faces", static_cast<long>(surface.num_faces()));
  j.field("vertices", static_cast<long>(n)).field("faces", static_cast<long>(input.num_faces()));
  j.field("cut_mesh_faces", static_cast<long>(out.cut.tm.num_faces()))
      .field("cut_vertices", cut_vertices);
  j.field("max_distance", phi_stats.max_distance).field("mean_distance", phi_stats.mean_distance);
  j.field("island_vertices_relabelled", absorbed);
  j.field("u_transferred", with_u).field("seconds", seconds).end_object();
  out.json = j.str();
  char buf[240];
  std::snprintf(buf, sizeof buf,
                "output on the input: the level set carried from %d to %d vertices "
                "(closest point up to %.3g away), %ld cut vertices, %.2f s",
                surface.num_vertices(), n, phi_stats.max_distance, cut_vertices, seconds);
  out.summary = buf;
  return out;
}

}  // namespace cutflow::api
