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

/// A new 1-D bool array from any container of truth values (std::vector<bool>, 0/1 bytes).
template <class Container>
pybind11::array_t<bool> to_numpy_bool(const Container& v) {
  pybind11::array_t<bool> out(static_cast<pybind11::ssize_t>(v.size()));
  auto o = out.template mutable_unchecked<1>();
  for (std::size_t i = 0; i < v.size(); ++i) o(static_cast<pybind11::ssize_t>(i)) = v[i] != 0;
  return out;
}

}  // namespace cgopt::python
