#pragma once
// C++ vectors as NumPy arrays: one copy helper for every binding file.

#include <vector>

#include <pybind11/numpy.h>

namespace cgopt::python {

/// A new 1-D array holding a copy of v.
template <class T>
pybind11::array_t<T> to_numpy(const std::vector<T>& v) {
  return pybind11::array_t<T>(static_cast<pybind11::ssize_t>(v.size()), v.data());
}

}  // namespace cgopt::python
