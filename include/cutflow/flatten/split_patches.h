#pragma once
/// \file split_patches.h
/// \brief The patches of a cut: one TriangleMesh per side and per connected component of that
/// side's faces, with the cut vertices duplicated per side (a CutMesh shares them).

#include "cutflow/cut/extract_cut_mesh.h"

#include <vector>

namespace cutflow {

/// \brief One connected patch of one side of a cut.
struct Patch {
  TriangleMesh tm;                 ///< the patch, same orientation and positions as the cut mesh
  int side = 0;                    ///< the side (0: φ < 0, 1: φ ≥ 0) its faces are on
  std::vector<int> vertex_to_cut;  ///< #V_patch: patch vertex → cut-mesh vertex
  std::vector<int> face_to_cut;    ///< #F_patch: patch face → cut-mesh face
};

/// \brief Splits `cut` into its patches.
/// \param cut a cut mesh (face_side of size #F, entries 0 or 1).
/// \returns the patches, ordered by side, then by their lowest cut-mesh face. Two faces belong to
///          the same patch when they are on the same side and share an edge (sharing only a
///          vertex does not connect them).
/// \throws InvalidInputError if face_side has the wrong size.
std::vector<Patch> split_patches(const CutMesh& cut);

}  // namespace cutflow
