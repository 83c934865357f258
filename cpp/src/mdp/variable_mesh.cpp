#include "cgopt/mdp/variable_mesh.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>
#include <string>

#include "fnv1a.hpp"

namespace cgopt {
namespace {
/// Node ids and box indices are int32 (Barycentric, Transitions).
constexpr std::int64_t kMaxIds = (std::int64_t{1} << 31) - 1;
}  // namespace

int MeshBox::depth() const {
  int d = 0;
  for (std::int8_t l : level) d += l;
  return d;
}

std::size_t VariableMesh::LatticeHash::operator()(const Lattice& c) const {
  std::uint64_t h = 0x9e3779b97f4a7c15ULL;
  for (std::int64_t v : c) {  // splitmix64 of each coordinate, combined
    std::uint64_t z = static_cast<std::uint64_t>(v) + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    h ^= z ^ (z >> 31);
  }
  return static_cast<std::size_t>(h);
}

VariableMesh::VariableMesh(const MeshSpec& spec) : uniform_(spec) {
  const MeshSpec& s = uniform_.spec();
  const int D = s.dims;
  roots_ = 1;
  for (int d = 0; d < D; ++d) {
    cells_[d] = d == 0 && s.periodic ? s.count[0] : s.count[d] - 1;
    roots_ *= cells_[d];
  }
  boxes_.resize(static_cast<std::size_t>(roots_));
  for (std::int64_t c = 0; c < roots_; ++c) {
    std::int64_t rest = c;
    MeshBox& box = boxes_[static_cast<std::size_t>(c)];
    for (int d = 0; d < D; ++d) {
      box.lower[d] = (rest % cells_[d]) << kMaxLevel;
      rest /= cells_[d];
    }
  }
  leaves_ = roots_;
}

std::vector<std::int32_t> VariableMesh::leaves() const {
  std::vector<std::int32_t> out;
  out.reserve(static_cast<std::size_t>(leaves_));
  for (std::size_t b = 0; b < boxes_.size(); ++b)
    if (boxes_[b].leaf()) out.push_back(static_cast<std::int32_t>(b));
  return out;
}

VariableMesh::Lattice VariableMesh::wrap(Lattice c) const {
  if (spec().periodic) {
    const std::int64_t n = std::int64_t{spec().count[0]} << kMaxLevel;
    c[0] %= n;
    if (c[0] < 0) c[0] += n;
  }
  return c;
}

std::int32_t VariableMesh::node_at(Lattice c) const {
  c = wrap(c);
  const std::int64_t mask = (std::int64_t{1} << kMaxLevel) - 1;
  bool on_uniform = true;
  for (int d = 0; d < dims(); ++d) on_uniform = on_uniform && (c[d] & mask) == 0;
  if (on_uniform) {
    std::array<int, kMeshDims> i{};
    for (int d = 0; d < dims(); ++d) {
      i[d] = static_cast<int>(c[d] >> kMaxLevel);
      if (i[d] < 0 || i[d] >= spec().count[d]) return -1;
    }
    return static_cast<std::int32_t>(uniform_.node_index(i));
  }
  const auto it = extra_ids_.find(c);
  return it == extra_ids_.end() ? -1 : it->second;
}

WalkerPoint VariableMesh::node_point(std::int64_t k) const {
  if (k < uniform_.num_nodes()) return uniform_.node_point(k);
  const Lattice& c = extra_.at(static_cast<std::size_t>(k - uniform_.num_nodes()));
  WalkerPoint x{};
  const double unit = 1.0 / static_cast<double>(std::int64_t{1} << kMaxLevel);
  for (int d = 0; d < dims(); ++d)
    x[d] = spec().min[d] + uniform_.spacing(d) * (static_cast<double>(c[d]) * unit);
  return x;
}

MeshCoords VariableMesh::node_coords(std::int64_t k) const {
  const WalkerPoint x = node_point(k);
  return {x[0], x[1], x[2], x[3]};
}

WalkerPoint VariableMesh::box_lower(std::int32_t b) const {
  const MeshBox& box = this->box(b);
  const double unit = 1.0 / static_cast<double>(std::int64_t{1} << kMaxLevel);
  WalkerPoint x{};
  for (int d = 0; d < dims(); ++d)
    x[d] = spec().min[d] + uniform_.spacing(d) * (static_cast<double>(box.lower[d]) * unit);
  return x;
}

WalkerPoint VariableMesh::box_upper(std::int32_t b) const {
  const MeshBox& box = this->box(b);
  const double unit = 1.0 / static_cast<double>(std::int64_t{1} << kMaxLevel);
  WalkerPoint x{};
  for (int d = 0; d < dims(); ++d)
    x[d] = spec().min[d] + uniform_.spacing(d) * (static_cast<double>(box.lower[d] + extent(box, d)) * unit);
  return x;
}

WalkerPoint VariableMesh::box_centre(std::int32_t b) const {
  const WalkerPoint lo = box_lower(b), hi = box_upper(b);
  WalkerPoint x{};
  for (int d = 0; d < dims(); ++d) x[d] = 0.5 * (lo[d] + hi[d]);
  return x;
}

int VariableMesh::box_corners(std::int32_t b, std::array<std::int32_t, kMaxBoxCorners>& nodes) const {
  const MeshBox& box = this->box(b);
  const int n = 1 << dims();
  for (int j = 0; j < n; ++j) {
    Lattice c = box.lower;
    for (int d = 0; d < dims(); ++d)
      if (j >> d & 1) c[d] += extent(box, d);
    nodes[static_cast<std::size_t>(j)] = node_at(c);
  }
  return n;
}

std::int32_t VariableMesh::locate(const std::array<double, kMeshDims>& x,
                                  std::array<double, kMeshDims>* frac) const {
  std::array<int, kMeshDims> cell{};
  std::array<double, kMeshDims> f{};
  if (!uniform_.locate(x, cell, f)) return -1;
  std::int64_t b = 0, stride = 1;
  for (int d = 0; d < dims(); ++d) {
    b += stride * cell[d];
    stride *= cells_[d];
  }
  while (!boxes_[static_cast<std::size_t>(b)].leaf()) {
    const MeshBox& box = boxes_[static_cast<std::size_t>(b)];
    const int d = box.split_dim;
    const double twice = 2.0 * f[d];  // exact; so is twice - 1 for twice in [1, 2]
    if (twice < 1.0) {
      f[d] = twice;
      b = box.child;
    } else {
      f[d] = twice - 1.0;
      b = box.child + 1;
    }
  }
  if (frac) *frac = f;
  return static_cast<std::int32_t>(b);
}

bool VariableMesh::interpolate(const std::array<double, kMeshDims>& x, Barycentric& out) const {
  std::array<double, kMeshDims> f{};
  const std::int32_t b = locate(x, &f);
  if (b < 0) return false;
  const MeshBox& box = boxes_[static_cast<std::size_t>(b)];
  Lattice v = box.lower;
  kuhn_simplex(
      f, dims(), node_at(v),
      [&](int d) {
        v[d] += extent(box, d);
        return node_at(v);
      },
      out);
  return true;
}

std::int64_t VariableMesh::nearest_node(const std::array<double, kMeshDims>& x) const {
  std::array<double, kMeshDims> f{};
  const std::int32_t b = locate(x, &f);
  if (b < 0) return -1;
  const MeshBox& box = boxes_[static_cast<std::size_t>(b)];
  Lattice c = box.lower;
  for (int d = 0; d < dims(); ++d)
    if (f[d] >= 0.5) c[d] += extent(box, d);
  return node_at(c);
}

int VariableMesh::coarsest_dim(std::int32_t b) const {
  const MeshBox& box = this->box(b);
  int best = 0;
  for (int d = 1; d < dims(); ++d)
    if (box.level[d] < box.level[best]) best = d;
  return best;
}

std::int32_t VariableMesh::node_or_add(const Lattice& c, std::vector<std::int32_t>& added) {
  const std::int32_t id = node_at(c);
  if (id >= 0) return id;
  if (num_nodes() >= kMaxIds) throw std::invalid_argument("variable mesh: more than 2^31 - 1 nodes");
  const auto k = static_cast<std::int32_t>(num_nodes());
  const Lattice w = wrap(c);
  extra_.push_back(w);
  extra_ids_.emplace(w, k);
  added.push_back(k);
  return k;
}

std::vector<std::int32_t> VariableMesh::split(std::int32_t b, int dim) {
  if (b < 0 || b >= num_boxes())
    throw std::invalid_argument("variable mesh: box " + std::to_string(b) + " does not exist (" +
                                std::to_string(num_boxes()) + " boxes)");
  if (!boxes_[static_cast<std::size_t>(b)].leaf())
    throw std::invalid_argument("variable mesh: box " + std::to_string(b) + " is not a leaf");
  if (dim < 0 || dim >= dims())
    throw std::invalid_argument("variable mesh: split dimension must be in [0, " + std::to_string(dims()) +
                                "), got " + std::to_string(dim));
  if (boxes_[static_cast<std::size_t>(b)].level[dim] >= kMaxLevel)
    throw std::invalid_argument("variable mesh: box " + std::to_string(b) + " was halved " +
                                std::to_string(kMaxLevel) + " times along dimension " + std::to_string(dim) +
                                " already (the most)");
  if (num_boxes() + 2 > kMaxIds) throw std::invalid_argument("variable mesh: more than 2^31 - 1 boxes");
  MeshBox lower = boxes_[static_cast<std::size_t>(b)];
  lower.parent = b;
  lower.level[dim] += 1;
  MeshBox upper = lower;
  upper.lower[dim] += extent(lower, dim);
  // The midpoints of the box's edges along dim: the upper child's lower face.
  std::vector<std::int32_t> added;
  const int n = 1 << dims();
  for (int j = 0; j < n; ++j) {
    if (j >> dim & 1) continue;
    Lattice c = upper.lower;
    for (int d = 0; d < dims(); ++d)
      if (d != dim && (j >> d & 1)) c[d] += extent(upper, d);
    node_or_add(c, added);
  }
  MeshBox& box = boxes_[static_cast<std::size_t>(b)];
  box.child = static_cast<std::int32_t>(boxes_.size());
  box.split_dim = static_cast<std::int8_t>(dim);
  boxes_.push_back(lower);
  boxes_.push_back(upper);
  leaves_ += 1;
  return added;
}

std::vector<VariableMesh::Split> VariableMesh::splits() const {
  std::vector<Split> out;
  for (std::size_t b = 0; b < boxes_.size(); ++b)
    if (!boxes_[b].leaf()) out.push_back({static_cast<std::int32_t>(b), boxes_[b].split_dim});
  std::sort(out.begin(), out.end(), [this](const Split& a, const Split& b) {
    return boxes_[static_cast<std::size_t>(a.box)].child < boxes_[static_cast<std::size_t>(b.box)].child;
  });
  return out;
}

VariableMesh VariableMesh::from_splits(const MeshSpec& spec, const std::vector<Split>& splits) {
  VariableMesh mesh(spec);
  for (std::size_t i = 0; i < splits.size(); ++i) {
    try {
      mesh.split(splits[i].box, splits[i].dim);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("variable mesh: split " + std::to_string(i) + " of " +
                                  std::to_string(splits.size()) + ": " + e.what());
    }
  }
  return mesh;
}

std::string VariableMesh::describe() const {
  if (num_boxes() == num_root_boxes()) return spec().describe();
  detail::Fnv1a h;
  for (const MeshBox& box : boxes_) h.add(&box.split_dim, sizeof box.split_dim);
  std::ostringstream s;
  s << spec().describe() << ";tree nodes=" << num_nodes() << " boxes=" << num_boxes() << " fnv1a=" << std::hex
    << h.h;
  return s.str();
}

bool interpolate_value(const VariableMesh& mesh, const std::vector<double>& v, const WalkerPoint& x,
                       double& out) {
  Barycentric b;
  if (!mesh.interpolate(x, b)) return false;
  out = 0.0;
  for (int k = 0; k < kSimplexVertices; ++k) out += b.weight[k] * v[static_cast<std::size_t>(b.node[k])];
  return true;
}

void require_node_entries(const std::string& who, const MeshSpec& spec, const VariableMesh* refined,
                          std::size_t entries, const std::string& what) {
  if (refined && refined->spec().describe() != spec.describe())
    throw std::invalid_argument(who + ": the refined mesh is of " + refined->spec().describe() +
                                ", the mesh is " + spec.describe());
  const std::int64_t nodes = refined ? refined->num_nodes() : spec.num_nodes();
  if (static_cast<std::int64_t>(entries) != nodes)
    throw std::invalid_argument(who + ": " + what + " has " + std::to_string(entries) +
                                " entries, the mesh " + std::to_string(nodes) + " nodes" +
                                (refined ? " (refined)" : ""));
}

}  // namespace cgopt
