#pragma once
/// \file vertex_penalty.h
/// \brief A user penalty η ≥ 0 per vertex on the cut's length (paper Sec. 7.1, Eq. 30):
/// E_η = ∫_γ η ds is added to E_total, and the constant α_L of the implicit length step becomes
/// the per-vertex weight α_L + η_i (Eq. 29 with the diagonal D_ii = α_L + η_i, LengthSmoother).
///
/// The values are given per vertex of the input file, in its order, and carried through the
/// loader's repairs (load_mesh.h): a vertex merged from several input vertices takes their
/// maximum, the copies of a split vertex each take its value. The loader merges exactly the
/// vertices with bit-identical coordinates (+0 = −0) and never moves one, so a loaded vertex
/// came from precisely the input vertices at its position.

#include "cutflow/cut/extract_cut_mesh.h"
#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/geometry/triangle_mesh.h"

#include <string>
#include <vector>

namespace cutflow {

/// \brief Reads a penalty file: one finite number ≥ 0 per line (surrounding blanks allowed,
/// lines that are empty or start with '#' are skipped), `expected` numbers in all.
/// \throws InvalidInputError naming the file and line for text, NaN/inf, a negative value or the
///         wrong count; IoError if the file cannot be read.
std::vector<double> read_vertex_penalty(const std::string& spec, long expected);

/// \brief Values given per input vertex (positions `input_points`, the file's order) moved to
/// the loaded mesh `loaded`: each loaded vertex takes the maximum over the input vertices at its
/// exact position (merged: max; split copies: the same value).
/// \throws InvalidInputError if a loaded vertex matches no input vertex (not expected).
Eigen::VectorXd transfer_input_vertex_values(const Eigen::MatrixX3d& input_points,
                                             const std::vector<double>& values,
                                             const TriangleMesh& loaded, const std::string& name);

/// \brief read_vertex_penalty for the vertices of the mesh file `mesh_path` (re-read as stored),
/// transferred to `loaded`, the result of load_mesh(mesh_path).
Eigen::VectorXd load_vertex_penalty(const std::string& spec, const std::string& mesh_path,
                                    const TriangleMesh& loaded);
/// \brief The same for a mesh given as arrays (input positions V).
Eigen::VectorXd load_vertex_penalty(const std::string& spec, const Eigen::MatrixXd& V,
                                    const TriangleMesh& loaded);

/// \brief ∫_γ η ds over the cut segments, η interpolated linearly inside each parent face (by
/// the barycentric coordinates of the segment ends); exact for the piecewise-linear η. `parent`
/// is the mesh the cut was extracted from, in the same coordinates as cut.tm.
double penalized_cut_length(const TriangleMesh& parent, const CutMesh& cut, const Eigen::VectorXd& eta);
double penalized_cut_length(const TriangleMesh& parent, const MultiCutMesh& cut,
                            const Eigen::VectorXd& eta);

}  // namespace cutflow
