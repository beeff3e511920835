#pragma once
/// \file vertex_values_file.h
/// \brief A text file of one number per mesh vertex (a painted density, a penalty, ...): one value
/// a line, in vertex order; blank lines and lines starting with '#' are skipped.

#include <Eigen/Core>

#include <string>

namespace cutflow {

struct VertexValuesRules {
  bool allow_negative = false;  ///< false: a value < 0 is an error
};

/// \brief Reads `path`, expecting exactly `count` values.
/// \param what names the file in messages, e.g. "density file" → "density file w.txt: line 7: ..."
/// \throws IoError if the file cannot be read; InvalidInputError naming the line for a value that
///         is not a number, NaN or infinite, negative (unless allowed), or for a wrong count (the
///         first extra line, or the last line when values are missing).
Eigen::VectorXd read_vertex_values(const std::string& path, int count, const std::string& what,
                                   const VertexValuesRules& rules = {});

}  // namespace cutflow
