#pragma once
/// @file
/// The arrays of a run folder as NumPy .npy (format version 1.0), which numpy.load reads directly.
/// They are written, like every file of a run folder, with write_file_atomically (file_writes.hpp:
/// a unique temporary name and a rename, so an interrupted run never leaves a half-written file
/// that looks whole).

#include <cstdint>
#include <string>
#include <vector>

#include "cgopt/core/file_writes.hpp"

namespace cgopt {

/// .npy bytes of a 1-D or 2-D (row-major) array; shape {n} or {rows, cols}.
std::string npy_bytes(const std::vector<double>& data, const std::vector<std::int64_t>& shape);
std::string npy_bytes(const std::vector<std::int32_t>& data, const std::vector<std::int64_t>& shape);
std::string npy_bytes(const std::vector<std::uint8_t>& data, const std::vector<std::int64_t>& shape);

}  // namespace cgopt
