#include "cutflow/core/vertex_values_file.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/parse_number.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <vector>

namespace cutflow {

Eigen::VectorXd read_vertex_values(const std::string& path, int count, const std::string& what,
                                   const VertexValuesRules& rules) {
  std::ifstream in(path);
  if (!in) throw IoError(what + " " + path + ": cannot open it");
  const std::string where = what + " " + path + ": ";
  std::vector<double> values;
  values.reserve(count > 0 ? static_cast<size_t>(count) : 0);
  std::string line;
  int lineno = 0, last_value_line = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    const auto e = line.find_last_not_of(" \t\r");
    const std::string item = line.substr(b, e - b + 1);
    const std::string at = where + "line " + std::to_string(lineno) + ": ";
    if (static_cast<int>(values.size()) == count)
      throw InvalidInputError(at + "one value more than the mesh's " + std::to_string(count) +
                              " vertices");
    const auto parsed = parse_double(item);
    if (!parsed) throw InvalidInputError(at + "'" + item + "' is not one number");
    const double x = *parsed;
    if (!std::isfinite(x)) throw InvalidInputError(at + "'" + item + "' is not finite");
    if (!rules.allow_negative && x < 0) throw InvalidInputError(at + "'" + item + "' is negative");
    values.push_back(x);
    last_value_line = lineno;
  }
  if (in.bad()) throw IoError(where + "read error");
  if (static_cast<int>(values.size()) != count)
    throw InvalidInputError(where + std::to_string(values.size()) + " values (the last on line " +
                            std::to_string(last_value_line) + ") for the mesh's " +
                            std::to_string(count) + " vertices");
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

}  // namespace cutflow
