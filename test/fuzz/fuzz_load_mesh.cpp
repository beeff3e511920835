// libFuzzer target for the input boundary: load_mesh() on arbitrary bytes must either return a
// valid mesh or throw cutflow::Error; anything else (crash, sanitizer report, other exception,
// hang) is a bug. The first byte picks the file extension, so every reader is reached; the rest
// is the file content. Built with -DCUTFLOW_BUILD_FUZZERS=ON (clang); run by scripts/fuzz.sh.

#include "cutflow/core/errors.h"
#include "cutflow/mesh/load_mesh.h"

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const char* const kExtensions[] = {".obj", ".off", ".ply", ".stl"};
  const char* ext = kExtensions[size > 0 ? data[0] % 4 : 0];
  const std::uint8_t* body = size > 0 ? data + 1 : data;
  const std::size_t body_size = size > 0 ? size - 1 : 0;

  // One file per process, rewritten for each input.
  static const std::string stem = "/tmp/cutflow_fuzz_" + std::to_string(getpid());
  const std::string path = stem + ext;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  if (body_size > 0) std::fwrite(body, 1, body_size, f);
  std::fclose(f);

  try {
    const cutflow::LoadResult r = cutflow::load_mesh(path);
    (void)r;
  } catch (const cutflow::Error&) {
    // Expected for malformed input.
  }
  std::remove(path.c_str());
  return 0;
}
