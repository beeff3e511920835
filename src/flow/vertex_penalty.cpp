#include "cutflow/flow/vertex_penalty.h"

#include "../mesh/polygon_soup.h"  // the input's vertices as stored, before repairs
#include "cutflow/core/errors.h"
#include "cutflow/core/vertex_values_file.h"

#include <array>
#include <cctype>
#include <cmath>
#include <map>

namespace cutflow {

namespace {

// The loader's merge key: exact coordinates with −0 read as +0 (repair_soup.cpp).
std::array<double, 3> position_key(double x, double y, double z) {
  return {{x == 0 ? 0.0 : x, y == 0 ? 0.0 : y, z == 0 ? 0.0 : z}};
}

// Barycentric coordinates of p in triangle (a, b, c), projected onto its plane.
Eigen::Vector3d barycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                            const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d e0 = b - a, e1 = c - a, d = p - a;
  const double d00 = e0.dot(e0), d01 = e0.dot(e1), d11 = e1.dot(e1);
  const double d20 = d.dot(e0), d21 = d.dot(e1), den = d00 * d11 - d01 * d01;
  if (!(den > 0)) return {1.0 / 3, 1.0 / 3, 1.0 / 3};
  const double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
  return {1 - v - w, v, w};
}

template <class Cut>
double penalized_length(const TriangleMesh& parent, const Cut& cut, const Eigen::VectorXd& eta) {
  CUTFLOW_CHECK(eta.size() == parent.num_vertices(),
                "penalized cut length: " + std::to_string(eta.size()) + " penalties for " +
                    std::to_string(parent.num_vertices()) + " vertices");
  double total = 0;
  for (size_t s = 0; s < cut.segments.size(); ++s) {
    const int f = cut.segment_face[s];
    const Eigen::Vector3i tri = parent.F.row(f);
    const Eigen::Vector3d a = parent.V.row(tri[0]), b = parent.V.row(tri[1]),
                          c = parent.V.row(tri[2]);
    const Eigen::Vector3d e(eta[tri[0]], eta[tri[1]], eta[tri[2]]);
    const Eigen::Vector3d p = cut.tm.V.row(cut.segments[s][0]),
                          q = cut.tm.V.row(cut.segments[s][1]);
    const double ep = barycentric(p, a, b, c).dot(e), eq = barycentric(q, a, b, c).dot(e);
    total += 0.5 * (ep + eq) * (q - p).norm();  // η linear along the segment
  }
  return total;
}

}  // namespace

Eigen::VectorXd transfer_input_vertex_values(const Eigen::MatrixX3d& input_points,
                                             const Eigen::VectorXd& values,
                                             const TriangleMesh& loaded, const std::string& name) {
  CUTFLOW_CHECK(values.size() == input_points.rows(),
                name + ": " + std::to_string(values.size()) + " values for " +
                    std::to_string(input_points.rows()) + " input vertices");
  std::map<std::array<double, 3>, double> at;  // position → max over the input vertices there
  for (Eigen::Index i = 0; i < input_points.rows(); ++i) {
    const auto key = position_key(input_points(i, 0), input_points(i, 1), input_points(i, 2));
    auto [it, inserted] = at.emplace(key, values[i]);
    if (!inserted) it->second = std::max(it->second, values[i]);
  }
  Eigen::VectorXd out(loaded.num_vertices());
  for (int v = 0; v < loaded.num_vertices(); ++v) {
    const auto it = at.find(position_key(loaded.V(v, 0), loaded.V(v, 1), loaded.V(v, 2)));
    if (it == at.end())
      throw InvalidInputError(name + ": loaded vertex " + std::to_string(v) +
                              " is at no input vertex's position");
    out[v] = it->second;
  }
  return out;
}

std::optional<PlyPropertySpec> parse_ply_property_spec(const std::string& spec) {
  const auto colon = spec.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == spec.size()) return std::nullopt;
  std::string path = spec.substr(0, colon), lower = path;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const auto ends_with = [&](const std::string& tail) {
    return lower.size() > tail.size() &&
           lower.compare(lower.size() - tail.size(), tail.size(), tail) == 0;
  };
  const std::string property = spec.substr(colon + 1);
  if (!(ends_with(".ply") || ends_with(".ply.gz")) || property.find('/') != std::string::npos)
    return std::nullopt;
  return PlyPropertySpec{path, property};
}

namespace {

// The values of a PLY property spec, checked, from `soup` (read with that property).
Eigen::VectorXd checked_property(const std::string& spec, const PlyPropertySpec& ply,
                                 const internal::PolygonSoup& soup, int count) {
  const std::vector<double>& v = soup.vertex_properties.at(ply.property);
  const std::string where = "penalty " + spec + ": ";
  if (static_cast<long>(v.size()) != count)
    throw InvalidInputError(where + std::to_string(v.size()) + " vertices in " + ply.path +
                            " for the mesh's " + std::to_string(count) + " input vertices");
  for (size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i]))
      throw InvalidInputError(where + "vertex " + std::to_string(i) + ": value is not finite");
    if (v[i] < 0)
      throw InvalidInputError(where + "vertex " + std::to_string(i) + ": value " +
                              std::to_string(v[i]) + " is negative (must be >= 0)");
  }
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

}  // namespace

Eigen::VectorXd read_penalty_values(const std::string& spec, int count) {
  const std::optional<PlyPropertySpec> ply = parse_ply_property_spec(spec);
  if (!ply) return read_vertex_values(spec, count, "penalty file");
  return checked_property(spec, *ply, internal::read_polygon_soup(ply->path, {ply->property}),
                          count);
}

Eigen::VectorXd load_vertex_penalty(const std::string& spec, const std::string& mesh_path,
                                    const TriangleMesh& loaded) {
  // A property of the input PLY itself: one read gives the positions and the values.
  const std::optional<PlyPropertySpec> ply = parse_ply_property_spec(spec);
  const bool same = ply && ply->path == mesh_path;
  const internal::PolygonSoup soup = internal::read_polygon_soup(
      mesh_path, same ? std::vector<std::string>{ply->property} : std::vector<std::string>{});
  Eigen::MatrixX3d points(static_cast<Eigen::Index>(soup.points.size()), 3);
  for (size_t i = 0; i < soup.points.size(); ++i)
    points.row(static_cast<Eigen::Index>(i)) << soup.points[i].x(), soup.points[i].y(),
        soup.points[i].z();
  const int count = static_cast<int>(points.rows());
  const Eigen::VectorXd values =
      same ? checked_property(spec, *ply, soup, count) : read_penalty_values(spec, count);
  return transfer_input_vertex_values(points, values, loaded, spec);
}

Eigen::VectorXd load_vertex_penalty(const std::string& spec, const Eigen::MatrixXd& V,
                                    const TriangleMesh& loaded) {
  return transfer_input_vertex_values(V, read_penalty_values(spec, static_cast<int>(V.rows())),
                                      loaded, spec);
}

double penalized_cut_length(const TriangleMesh& parent, const CutMesh& cut,
                            const Eigen::VectorXd& eta) {
  return penalized_length(parent, cut, eta);
}

double penalized_cut_length(const TriangleMesh& parent, const MultiCutMesh& cut,
                            const Eigen::VectorXd& eta) {
  return penalized_length(parent, cut, eta);
}

}  // namespace cutflow
