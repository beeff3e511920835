#pragma once
/// \file obj_uv_check.h
/// \brief What a reader of cut_mesh.obj finds in its texture coordinates, computed as
/// ../shared/tools/uvcheck.py computes it (signed area of the vt triangle in doubles), in C++ so
/// the tests need nothing the setup script does not install.

#include <string>

namespace cutflow::test {

struct ObjUvCounts {
  long faces = 0;             ///< `f` lines
  long faces_without_uv = 0;  ///< of them, without vt indices
  long nonpositive_uv = 0;    ///< of the rest, whose vt triangle has signed area ≤ 0
};

/// Reads the OBJ at `path` (triangles with v/vt indices). \throws std::runtime_error if it
/// cannot be read or indexes a missing vt.
ObjUvCounts obj_uv_counts(const std::string& path);

}  // namespace cutflow::test
