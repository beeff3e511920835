#include "cutflow/flow/vertex_penalty.h"

#include "cutflow/core/errors.h"
#include "../mesh/polygon_soup.h"  // the input's vertices as stored, before repairs

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>

namespace cutflow {

namespace {

// The loader's merge key: exact coordinates with −0 read as +0 (repair_soup.cpp).
std::array<double, 3> position_key(double x, double y, double z) {
  return {{x == 0 ? 0.0 : x, y == 0 ? 0.0 : y, z == 0 ? 0.0 : z}};
}

std::string trimmed(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r\f\v");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r\f\v");
  return s.substr(a, b - a + 1);
}

std::string shown(const std::string& t) {
  std::string s;
  for (char c : t.substr(0, 24)) s += (c >= 32 && c < 127) ? c : '?';
  return t.size() > 24 ? s + "..." : s;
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
  CUTFLOW_CHECK(eta.size() == parent.num_vertices(), "penalized cut length: " +
                std::to_string(eta.size()) + " penalties for " +
                std::to_string(parent.num_vertices()) + " vertices");
  double total = 0;
  for (size_t s = 0; s < cut.segments.size(); ++s) {
    const int f = cut.segment_face[s];
    const Eigen::Vector3i tri = parent.F.row(f);
    const Eigen::Vector3d a = parent.V.row(tri[0]), b = parent.V.row(tri[1]), c = parent.V.row(tri[2]);
    const Eigen::Vector3d e(eta[tri[0]], eta[tri[1]], eta[tri[2]]);
    const Eigen::Vector3d p = cut.tm.V.row(cut.segments[s][0]), q = cut.tm.V.row(cut.segments[s][1]);
    const double ep = barycentric(p, a, b, c).dot(e), eq = barycentric(q, a, b, c).dot(e);
    total += 0.5 * (ep + eq) * (q - p).norm();  // η linear along the segment
  }
  return total;
}

}  // namespace

std::vector<double> read_vertex_penalty(const std::string& path, long expected) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open the penalty file");
  std::vector<double> values;
  std::string line;
  long line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trimmed(line);
    if (t.empty() || t[0] == '#') continue;
    const std::string where = path + ":" + std::to_string(line_no) + ": ";
    double x = 0;
    const char* begin = t.data() + (t[0] == '+' ? 1 : 0);
    const auto r = std::from_chars(begin, t.data() + t.size(), x);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size())
      throw InvalidInputError(where + "expected one number, got '" + shown(t) + "'");
    if (!std::isfinite(x)) throw InvalidInputError(where + "penalty is not finite ('" + shown(t) + "')");
    if (x < 0) throw InvalidInputError(where + "penalty " + t + " is negative (must be >= 0)");
    if (static_cast<long>(values.size()) == expected)
      throw InvalidInputError(where + "more penalties than the mesh's " + std::to_string(expected) +
                              " input vertices");
    values.push_back(x);
  }
  if (in.bad()) throw IoError(path + ": read failed");
  if (static_cast<long>(values.size()) != expected)
    throw InvalidInputError(path + ":" + std::to_string(line_no) + ": " +
                            std::to_string(values.size()) + " penalties for the mesh's " +
                            std::to_string(expected) + " input vertices (one per line, in the "
                            "file's vertex order)");
  return values;
}

Eigen::VectorXd transfer_input_vertex_values(const Eigen::MatrixX3d& input_points,
                                             const std::vector<double>& values,
                                             const TriangleMesh& loaded, const std::string& name) {
  CUTFLOW_CHECK(static_cast<Eigen::Index>(values.size()) == input_points.rows(),
                name + ": " + std::to_string(values.size()) + " values for " +
                    std::to_string(input_points.rows()) + " input vertices");
  std::map<std::array<double, 3>, double> at;  // position → max over the input vertices there
  for (Eigen::Index i = 0; i < input_points.rows(); ++i) {
    const auto key = position_key(input_points(i, 0), input_points(i, 1), input_points(i, 2));
    auto [it, inserted] = at.emplace(key, values[static_cast<size_t>(i)]);
    if (!inserted) it->second = std::max(it->second, values[static_cast<size_t>(i)]);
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

Eigen::VectorXd load_vertex_penalty(const std::string& spec, const std::string& mesh_path,
                                    const TriangleMesh& loaded) {
  const internal::PolygonSoup soup = internal::read_polygon_soup(mesh_path);
  Eigen::MatrixX3d points(static_cast<Eigen::Index>(soup.points.size()), 3);
  for (size_t i = 0; i < soup.points.size(); ++i)
    points.row(static_cast<Eigen::Index>(i)) << soup.points[i].x(), soup.points[i].y(), soup.points[i].z();
  return transfer_input_vertex_values(points, read_vertex_penalty(spec, points.rows()), loaded, spec);
}

Eigen::VectorXd load_vertex_penalty(const std::string& spec, const Eigen::MatrixXd& V,
                                    const TriangleMesh& loaded) {
  return transfer_input_vertex_values(V, read_vertex_penalty(spec, V.rows()), loaded, spec);
}

double penalized_cut_length(const TriangleMesh& parent, const CutMesh& cut, const Eigen::VectorXd& eta) {
  return penalized_length(parent, cut, eta);
}

double penalized_cut_length(const TriangleMesh& parent, const MultiCutMesh& cut,
                            const Eigen::VectorXd& eta) {
  return penalized_length(parent, cut, eta);
}

}  // namespace cutflow
