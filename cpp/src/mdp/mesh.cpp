#include "cgopt/mdp/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace cgopt {

MeshSpec MeshSpec::paper() { return MeshSpec{}; }

MeshSpec MeshSpec::line(int count, double lo, double hi) {
  MeshSpec s;
  s.dims = 1;
  s.periodic = false;
  s.count = {count, 1, 1, 1};
  s.min = {lo, 0.0, 0.0, 0.0};
  s.max = {hi, 0.0, 0.0, 0.0};
  return s;
}

MeshSpec MeshSpec::periodic_and_line(int periodic_count, double period, int count, double lo, double hi) {
  MeshSpec s;
  s.dims = 2;
  s.periodic = true;
  s.count = {periodic_count, count, 1, 1};
  s.min = {0.0, lo, 0.0, 0.0};
  s.max = {period, hi, 0.0, 0.0};
  return s;
}

std::int64_t MeshSpec::num_nodes() const {
  std::int64_t n = 1;
  for (int d = 0; d < dims && d < kMeshDims; ++d) n *= count[d];
  return n;
}

void MeshSpec::validate() const {
  static const char* names[kMeshDims] = {"x1", "x2", "dtheta1", "dtheta2"};
  if (dims < 1 || dims > kMeshDims)
    throw std::invalid_argument("mesh: dims must be in [1, " + std::to_string(kMeshDims) + "], got " +
                                std::to_string(dims));
  for (int d = 0; d < dims; ++d) {
    const int least = d == 0 && periodic ? 1 : 2;
    if (count[d] < least) {
      std::ostringstream s;
      s << "mesh." << names[d] << ": count must be >= " << least << ", got " << count[d];
      throw std::invalid_argument(s.str());
    }
    if (!std::isfinite(min[d]) || !std::isfinite(max[d]) || !(max[d] > min[d])) {
      std::ostringstream s;
      s << "mesh." << names[d] << ": need finite min < max";
      if (d > 0) s << " (" << names[d] << "_min < " << names[d] << "_max)";
      s << ", got [" << min[d] << ", " << max[d] << "]";
      throw std::invalid_argument(s.str());
    }
  }
  if (periodic && min[0] != 0.0)
    throw std::invalid_argument("mesh.x1: min must be 0 (X1m spans one terrain period)");
  if (num_nodes() > (std::int64_t{1} << 31) - 1)
    throw std::invalid_argument("mesh: more than 2^31 - 1 nodes");
}

std::string MeshSpec::describe() const {
  std::ostringstream s;
  s.precision(17);
  const bool paper_layout = dims == kMeshDims && periodic;  // the text transition files have always had
  if (!paper_layout) s << "dims=" << dims << ";";
  for (int d = 0; d < dims; ++d)
    s << (d ? ";" : "") << count[d] << "[" << min[d] << "," << max[d] << (d == 0 && periodic ? ")" : "]");
  return s.str();
}

Mesh::Mesh(const MeshSpec& spec) : spec_(spec) {
  spec_.validate();
  num_nodes_ = spec_.num_nodes();
  dims_ = spec_.dims;
  h_[0] =
      spec_.periodic ? spec_.period() / spec_.count[0] : (spec_.max[0] - spec_.min[0]) / (spec_.count[0] - 1);
  for (int d = 1; d < dims_; ++d) h_[d] = (spec_.max[d] - spec_.min[d]) / (spec_.count[d] - 1);
  stride_[0] = 1;
  for (int d = 1; d < dims_; ++d) stride_[d] = stride_[d - 1] * spec_.count[d - 1];
}

std::array<int, kMeshDims> Mesh::node_indices(std::int64_t k) const {
  std::array<int, kMeshDims> i{};
  for (int d = 0; d < dims_; ++d) {
    i[d] = static_cast<int>(k % spec_.count[d]);
    k /= spec_.count[d];
  }
  return i;
}

std::int64_t Mesh::node_index(const std::array<int, kMeshDims>& i) const {
  std::int64_t k = 0;
  for (int d = 0; d < dims_; ++d) k += stride_[d] * i[d];
  return k;
}

MeshCoords Mesh::node_coords(std::int64_t k) const {
  const auto i = node_indices(k);
  return {spec_.min[0] + h_[0] * i[0], spec_.min[1] + h_[1] * i[1], spec_.min[2] + h_[2] * i[2],
          spec_.min[3] + h_[3] * i[3]};
}

WalkerPoint Mesh::node_point(std::int64_t k) const {
  const auto i = node_indices(k);
  WalkerPoint x{};
  for (int d = 0; d < dims_; ++d) x[d] = spec_.min[d] + h_[d] * i[d];
  return x;
}

namespace {
/// Cell index and fraction of coordinate u along a dimension; false if outside.
bool locate_axis(double u, double lo, double h, int n, bool periodic, double period, int& cell,
                 double& frac) {
  if (!std::isfinite(u)) return false;
  if (periodic) {
    double w = std::fmod(u - lo, period);
    if (w < 0.0) w += period;
    double s = w / h;
    cell = static_cast<int>(std::floor(s));
    frac = s - cell;
    if (cell >= n) {  // rounding at the top edge
      cell = 0;
      frac = 0.0;
    }
    return true;
  }
  const double s = (u - lo) / h;
  if (s < 0.0 || s > n - 1) return false;
  cell = std::min(static_cast<int>(std::floor(s)), n - 2);
  frac = s - cell;
  return true;
}
}  // namespace

bool Mesh::locate(const std::array<double, kMeshDims>& x, std::array<int, kMeshDims>& cell,
                  std::array<double, kMeshDims>& frac) const {
  for (int d = 0; d < dims_; ++d)
    if (!locate_axis(x[d], spec_.min[d], h_[d], spec_.count[d], d == 0 && spec_.periodic, spec_.period(),
                     cell[d], frac[d]))
      return false;
  return true;
}

bool Mesh::interpolate(const std::array<double, kMeshDims>& x, Barycentric& out) const {
  std::array<int, kMeshDims> cell{};
  std::array<double, kMeshDims> f{};
  if (!locate(x, cell, f)) return false;
  const bool periodic = spec_.periodic;
  std::array<int, kMeshDims> v = cell;
  kuhn_simplex(
      f, dims_, static_cast<std::int32_t>(node_index(v)),
      [&](int d) {
        v[d] += 1;
        if (d == 0 && periodic && v[d] == spec_.count[0]) v[d] = 0;  // wrap X1m
        return static_cast<std::int32_t>(node_index(v));
      },
      out);
  return true;
}

std::int64_t Mesh::nearest_node(const std::array<double, kMeshDims>& x) const {
  std::array<int, kMeshDims> i{};
  for (int d = 0; d < dims_; ++d) {
    int cell = 0;
    double frac = 0.0;
    const bool wraps = d == 0 && spec_.periodic;
    if (!locate_axis(x[d], spec_.min[d], h_[d], spec_.count[d], wraps, spec_.period(), cell, frac)) return -1;
    i[d] = cell + (frac >= 0.5 ? 1 : 0);
    if (wraps && i[d] == spec_.count[0]) i[d] = 0;
  }
  return node_index(i);
}

}  // namespace cgopt
