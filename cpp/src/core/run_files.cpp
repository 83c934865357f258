#include "cgopt/core/run_files.hpp"

#include <sstream>
#include <stdexcept>

namespace cgopt {

namespace {
template <class T>
std::string npy(const std::vector<T>& data, const std::vector<std::int64_t>& shape, const char* descr) {
  std::int64_t n = 1;
  for (std::int64_t s : shape) n *= s;
  if (shape.empty() || shape.size() > 2 || n != static_cast<std::int64_t>(data.size()))
    throw std::invalid_argument("npy: shape does not match the data");
  std::ostringstream dict;
  dict << "{'descr': '" << descr << "', 'fortran_order': False, 'shape': (";
  for (std::size_t i = 0; i < shape.size(); ++i)
    dict << shape[i] << (shape.size() == 1 || i + 1 < shape.size() ? ", " : "");
  dict << "), }";
  std::string header = dict.str();
  // magic (6) + version (2) + header length (2) + header, padded with spaces to a multiple of 64,
  // ending in a newline.
  const std::size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  std::string out("\x93NUMPY\x01\x00", 8);
  const auto len = static_cast<std::uint16_t>(header.size());
  out.push_back(static_cast<char>(len & 0xff));
  out.push_back(static_cast<char>(len >> 8));
  out += header;
  out.append(reinterpret_cast<const char*>(data.data()), data.size() * sizeof(T));
  return out;
}
}  // namespace

std::string npy_bytes(const std::vector<double>& d, const std::vector<std::int64_t>& s) {
  return npy(d, s, "<f8");
}
std::string npy_bytes(const std::vector<std::int32_t>& d, const std::vector<std::int64_t>& s) {
  return npy(d, s, "<i4");
}
std::string npy_bytes(const std::vector<std::uint8_t>& d, const std::vector<std::int64_t>& s) {
  return npy(d, s, "|u1");
}

}  // namespace cgopt
