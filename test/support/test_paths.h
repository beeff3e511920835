#pragma once
/// \file test_paths.h
/// \brief Where the tests find their meshes, resolved relative to the repository (no machine's
/// absolute folder is ever compiled in).
///
/// - Bundled meshes (examples/data, test/data) are inside the repository: fast tests use only
/// these.
/// - The shared real meshes live in `../shared/meshes` beside the repository root, as CI lays it
///   out; the environment variable CUTFLOW_MESH_DIR overrides that folder. Tests that read them are
///   in the `slow` suite.

#include <cstdlib>
#include <string>

namespace cutflow::test {

/// The shared mesh folder: $CUTFLOW_MESH_DIR if set, else <repository>/../shared/meshes.
inline std::string shared_mesh_dir() {
  const char* env = std::getenv("CUTFLOW_MESH_DIR");
  return env && *env ? std::string(env) : std::string(CUTFLOW_SHARED_DIR) + "/meshes";
}
/// A mesh of the shared set, by file name.
inline std::string shared_mesh(const std::string& name) { return shared_mesh_dir() + "/" + name; }
/// A mesh bundled in test/data (small copies of shared meshes, see test/data/README.md).
inline std::string bundled_mesh(const std::string& name) {
  return std::string(CUTFLOW_TEST_DATA_DIR) + "/" + name;
}
/// The bundled spot mesh (examples/data/spot.obj, identical to the shared set's spot.obj).
inline std::string bundled_spot() { return std::string(CUTFLOW_EXAMPLES_DATA_DIR) + "/spot.obj"; }

}  // namespace cutflow::test
