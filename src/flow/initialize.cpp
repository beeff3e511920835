#include "cutflow/flow/initialize.h"

#include "cutflow/core/errors.h"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <vector>

namespace cutflow {

Eigen::VectorXd plane_level_set(const TriangleMesh& tm, const Eigen::Vector3d& n, double D) {
  const double len = n.norm();
  if (!(len > 0) || !std::isfinite(len) || !std::isfinite(D))
    throw ArgumentError("plane init: the normal must be a finite nonzero vector");
  return (tm.V * n).array() / len - D / len;
}

namespace {

std::vector<double> parse_numbers(const std::string& body, const std::string& spec) {
  std::vector<double> out;
  std::stringstream ss(body);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      out.push_back(std::stod(item, &used));
      if (used != item.size() || !std::isfinite(out.back())) throw std::invalid_argument("");
    } catch (const std::exception&) {
      throw ArgumentError("--init " + spec + ": '" + item + "' is not a number");
    }
  }
  return out;
}

}  // namespace

std::string effective_init_spec(const TriangleMesh& tm, const std::string& spec) {
  if (!spec.empty()) return spec;
  // Default: a plane through the centroid, normal to the longest bounding-box axis, which cuts
  // most shapes into two comparable halves.
  const Eigen::Vector3d lo = tm.V.colwise().minCoeff(), hi = tm.V.colwise().maxCoeff();
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const Eigen::Vector3d c = tm.V.colwise().mean();
  std::ostringstream os;
  os << std::setprecision(17) << "plane:" << (axis == 0) << "," << (axis == 1) << "," << (axis == 2)
     << "," << c[axis];
  return os.str();
}

Eigen::VectorXd initial_level_set(const TriangleMesh& tm, const std::string& spec_in) {
  const std::string spec = effective_init_spec(tm, spec_in);
  const auto colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string body = colon == std::string::npos ? "" : spec.substr(colon + 1);
  if (kind == "plane") {
    const auto x = parse_numbers(body, spec);
    if (x.size() != 4) throw ArgumentError("--init " + spec + ": expected plane:NX,NY,NZ,D");
    return plane_level_set(tm, Eigen::Vector3d(x[0], x[1], x[2]), x[3]);
  }
  throw ArgumentError("--init " + spec + ": unknown initialization '" + kind +
                      "' (supported: plane:NX,NY,NZ,D)");
}

}  // namespace cutflow
