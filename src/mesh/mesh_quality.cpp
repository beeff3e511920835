#include "cutflow/mesh/mesh_quality.h"

#include "cutflow/core/json_writer.h"
#include "cutflow/geometry/operators.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace cutflow {

namespace {

// Value at fraction q of a sorted vector (nearest rank).
double percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const auto k = static_cast<size_t>(std::llround(q * static_cast<double>(sorted.size() - 1)));
  return sorted[std::min(k, sorted.size() - 1)];
}

std::string format(const char* fmt, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

}  // namespace

std::string MeshQualityReport::to_json() const {
  JsonWriter j;
  j.begin_object();
  j.field("faces", faces).field("edges", edges).field("slivers", slivers);
  j.field("sliver_aspect", sliver_aspect).field("max_aspect_ratio", max_aspect_ratio);
  j.field("median_aspect_ratio", median_aspect_ratio).field("max_valence", max_valence);
  j.field("min_edge_length", min_edge_length).field("max_edge_length", max_edge_length);
  j.field("edge_length_ratio", edge_length_ratio);
  j.field("edge_length_ratio_p99_p1", edge_length_ratio_p99_p1);
  j.field("edge_length_cv", edge_length_cv);
  j.end_object();
  return j.str();
}

MeshQualityReport assess_mesh_quality(const TriangleMesh& tm, const MeshQualityOptions& options) {
  MeshQualityReport r;
  r.faces = tm.num_faces();
  r.sliver_aspect = options.sliver_aspect;
  if (tm.num_faces() == 0) return r;

  const Eigen::VectorXd aspect = face_aspect_ratios(tm);
  for (int f = 0; f < tm.num_faces(); ++f)
    if (aspect[f] > options.sliver_aspect) ++r.slivers;
  r.max_aspect_ratio = aspect.maxCoeff();
  std::vector<double> sorted_aspect(aspect.data(), aspect.data() + aspect.size());
  std::sort(sorted_aspect.begin(), sorted_aspect.end());
  r.median_aspect_ratio = percentile(sorted_aspect, 0.5);

  // Undirected edges once each: sort the (min, max) pairs of all face sides.
  std::vector<std::pair<int, int>> sides;
  sides.reserve(3 * static_cast<size_t>(tm.num_faces()));
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = tm.F(f, k), b = tm.F(f, (k + 1) % 3);
      sides.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(sides.begin(), sides.end());
  sides.erase(std::unique(sides.begin(), sides.end()), sides.end());
  r.edges = static_cast<long>(sides.size());

  std::vector<int> valence(static_cast<size_t>(tm.num_vertices()), 0);
  std::vector<double> lengths;
  lengths.reserve(sides.size());
  for (const auto& [a, b] : sides) {
    ++valence[a];
    ++valence[b];
    lengths.push_back((tm.V.row(a) - tm.V.row(b)).norm());
  }
  r.max_valence = *std::max_element(valence.begin(), valence.end());
  std::sort(lengths.begin(), lengths.end());
  r.min_edge_length = lengths.front();
  r.max_edge_length = lengths.back();
  r.edge_length_ratio = r.min_edge_length > 0 ? r.max_edge_length / r.min_edge_length : 0;
  const double p1 = percentile(lengths, 0.01), p99 = percentile(lengths, 0.99);
  r.edge_length_ratio_p99_p1 = p1 > 0 ? p99 / p1 : 0;
  double sum = 0, sum2 = 0;
  for (double l : lengths) {
    sum += l;
    sum2 += l * l;
  }
  const double n = static_cast<double>(lengths.size()), mean = sum / n;
  r.edge_length_cv = mean > 0 ? std::sqrt(std::max(0.0, sum2 / n - mean * mean)) / mean : 0;

  // Warnings name the remedy, since the flow's accuracy depends on the triangulation.
  const double sliver_fraction = static_cast<double>(r.slivers) / static_cast<double>(r.faces);
  if (r.slivers > 0 && sliver_fraction > options.sliver_fraction_warn)
    r.warnings.push_back(format("%.0f of %.0f faces (%.2g%%) are slivers", double(r.slivers),
                                double(r.faces), 100 * sliver_fraction) +
                         format(" (aspect ratio > %g, max %.3g); consider --remesh",
                                options.sliver_aspect, r.max_aspect_ratio));
  if (r.max_valence > options.valence_warn)
    r.warnings.push_back(format("a vertex has valence %.0f (> %.0f); consider --remesh",
                                r.max_valence, options.valence_warn));
  if (p1 == 0 && p99 > 0)
    r.warnings.push_back("over 1% of the edges have zero length; consider --remesh");
  else if (r.edge_length_ratio_p99_p1 > options.edge_ratio_warn)
    r.warnings.push_back(
        format("edge lengths vary by a factor %.3g (99th/1st percentile, > %g);"
               " consider --remesh",
               r.edge_length_ratio_p99_p1, options.edge_ratio_warn));
  return r;
}

}  // namespace cutflow
