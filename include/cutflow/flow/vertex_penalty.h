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

#include <optional>
#include <string>
#include <vector>

namespace cutflow {

/// \brief A penalty spec naming a PLY vertex property: "PATH.ply:NAME" (also .ply.gz, any case).
struct PlyPropertySpec {
  std::string path, property;
};
/// \brief The PLY form of a penalty spec, or nullopt for a text file (core/vertex_values_file.h).
std::optional<PlyPropertySpec> parse_ply_property_spec(const std::string& spec);

/// \brief The penalty values per input vertex, `count` of them: the scalar vertex property NAME
/// of the PLY file PATH for "PATH.ply:NAME" (PATH may be the input mesh itself; another PLY must
/// list as many vertices, in the input's order), else a text file of one value a line
/// (read_vertex_values, "penalty file").
/// \throws InvalidInputError naming the file and the line (text) or vertex (PLY) for text, NaN or
///         inf, a negative value, the wrong count or a missing property; IoError if unreadable.
Eigen::VectorXd read_penalty_values(const std::string& spec, int count);

/// \brief Values given per input vertex (positions `input_points`, the file's order) moved to
/// the loaded mesh `loaded`: each loaded vertex takes the maximum over the input vertices at its
/// exact position (merged: max; split copies: the same value).
/// \throws InvalidInputError if a loaded vertex matches no input vertex (not expected).
Eigen::VectorXd transfer_input_vertex_values(const Eigen::MatrixX3d& input_points,
                                             const Eigen::VectorXd& values,
                                             const TriangleMesh& loaded, const std::string& name);

/// \brief read_penalty_values for the vertices of the mesh file `mesh_path` (re-read as stored),
/// transferred to `loaded`, the result of load_mesh(mesh_path).
Eigen::VectorXd load_vertex_penalty(const std::string& spec, const std::string& mesh_path,
                                    const TriangleMesh& loaded);
/// \brief The same for a mesh given as arrays (input positions V).
Eigen::VectorXd load_vertex_penalty(const std::string& spec, const Eigen::MatrixXd& V,
                                    const TriangleMesh& loaded);

/// \brief ∫_γ η ds over the cut segments, η interpolated linearly inside each parent face (by
/// the barycentric coordinates of the segment ends); exact for the piecewise-linear η. `parent`
/// is the mesh the cut was extracted from, in the same coordinates as cut.tm.
double penalized_cut_length(const TriangleMesh& parent, const CutMesh& cut,
                            const Eigen::VectorXd& eta);
double penalized_cut_length(const TriangleMesh& parent, const MultiCutMesh& cut,
                            const Eigen::VectorXd& eta);

}  // namespace cutflow
