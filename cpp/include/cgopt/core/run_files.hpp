#pragma once
/// @file
/// Writing the files of a run folder so an interrupted run never leaves a half-written file that
/// looks whole: every file is written to "<name>.tmp" and renamed into place.
/// Arrays are written as NumPy .npy (format version 1.0), which numpy.load reads directly.

#include <cstdint>
#include <string>
#include <vector>

namespace cgopt {

/// Writes `bytes` to `path` atomically (temporary file + rename). Throws std::runtime_error.
void write_file_atomically(const std::string& path, const std::string& bytes);

/// .npy bytes of a 1-D or 2-D (row-major) array; shape {n} or {rows, cols}.
std::string npy_bytes(const std::vector<double>& data, const std::vector<std::int64_t>& shape);
std::string npy_bytes(const std::vector<std::int32_t>& data, const std::vector<std::int64_t>& shape);
std::string npy_bytes(const std::vector<std::uint8_t>& data, const std::vector<std::int64_t>& shape);

}  // namespace cgopt
