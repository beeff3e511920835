#pragma once
/// \file atomic_file.h
/// \brief Every output file is written to a temporary name and renamed when complete, so a
/// crash never leaves a half-written output.

#include <string>

namespace cutflow {

/// \brief Writes `text` to `path` atomically (temporary file, then rename).
/// \throws IoError if the file cannot be written.
void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace cutflow
