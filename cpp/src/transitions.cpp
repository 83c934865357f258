#include "cgopt/transitions.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "fnv1a.hpp"

namespace cgopt {
namespace {

constexpr char kMagic[8] = {'C', 'G', 'O', 'P', 'T', 'T', 'R', 'N'};
constexpr std::uint32_t kFormatVersion = 1;

using detail::Fnv1a;

class Writer {
 public:
  explicit Writer(const std::string& path) : out_(path, std::ios::binary | std::ios::trunc) {
    if (!out_) throw TransitionsFileError("cannot write " + path);
  }
  void write(const void* data, std::size_t n) {
    out_.write(static_cast<const char*>(data), static_cast<std::streamsize>(n));
    sum_.add(data, n);
  }
  template <class T>
  void value(const T& v) {
    write(&v, sizeof v);
  }
  template <class T>
  void array(const std::vector<T>& v) {
    write(v.data(), v.size() * sizeof(T));
  }
  void finish(const std::string& path) {
    const std::uint64_t checksum = sum_.h;
    out_.write(reinterpret_cast<const char*>(&checksum), sizeof checksum);
    out_.flush();
    if (!out_) throw TransitionsFileError("cannot write " + path);
  }

 private:
  std::ofstream out_;
  Fnv1a sum_;
};

class Reader {
 public:
  Reader(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) throw TransitionsFileError(path + ": cannot open");
    in_.seekg(0, std::ios::end);
    size_ = static_cast<std::uint64_t>(in_.tellg());
    in_.seekg(0);
  }
  void read(void* data, std::size_t n) {
    if (consumed_ + n + sizeof(std::uint64_t) > size_) throw TransitionsFileError(path_ + ": truncated");
    in_.read(static_cast<char*>(data), static_cast<std::streamsize>(n));
    if (!in_) throw TransitionsFileError(path_ + ": read error");
    sum_.add(data, n);
    consumed_ += n;
  }
  template <class T>
  T value() {
    T v{};
    read(&v, sizeof v);
    return v;
  }
  template <class T>
  void array(std::vector<T>& v, std::size_t n) {
    if (n * sizeof(T) > size_) throw TransitionsFileError(path_ + ": truncated");
    v.resize(n);
    read(v.data(), n * sizeof(T));
  }
  void finish() {
    std::uint64_t stored = 0;
    in_.read(reinterpret_cast<char*>(&stored), sizeof stored);
    if (!in_) throw TransitionsFileError(path_ + ": truncated");
    if (consumed_ + sizeof stored != size_) throw TransitionsFileError(path_ + ": trailing bytes");
    if (stored != sum_.h) throw TransitionsFileError(path_ + ": checksum mismatch (corrupted file)");
  }

 private:
  std::string path_;
  std::ifstream in_;
  std::uint64_t size_ = 0, consumed_ = 0;
  Fnv1a sum_;
};
}  // namespace

void Transitions::resize(std::int64_t nodes, int actions) {
  num_nodes = nodes;
  num_actions = actions;
  const auto rows = static_cast<std::size_t>(num_rows());
  successor.assign(rows * kSimplexVertices, 0);
  weight.assign(rows * kSimplexVertices, 0.0f);
  for (std::size_t r = 0; r < rows; ++r) successor[r * kSimplexVertices] = kFall;
  reward.assign(rows, 0.0);
  outcome.assign(rows, 0);
}

std::size_t Transitions::memory_bytes() const {
  return successor.size() * sizeof(std::int32_t) + weight.size() * sizeof(float) +
         reward.size() * sizeof(double) + outcome.size();
}

void Transitions::save(const std::string& path) const {
  const std::string tmp = path + ".tmp";
  {
    Writer w(tmp);
    w.write(kMagic, sizeof kMagic);
    w.value(kFormatVersion);
    w.value(static_cast<std::uint64_t>(identity.size()));
    w.write(identity.data(), identity.size());
    w.value(static_cast<std::int64_t>(num_nodes));
    w.value(static_cast<std::int32_t>(num_actions));
    w.array(successor);
    w.array(weight);
    w.array(reward);
    w.array(outcome);
    w.finish(tmp);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw TransitionsFileError("cannot rename " + tmp + " to " + path + ": " + ec.message());
}

Transitions Transitions::load(const std::string& path, const std::string& expected_identity) {
  Reader r(path);
  char magic[8];
  r.read(magic, sizeof magic);
  if (std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    throw TransitionsFileError(path + ": not a cgopt transitions file");
  const auto version = r.value<std::uint32_t>();
  if (version != kFormatVersion)
    throw TransitionsFileError(path + ": format version " + std::to_string(version) + ", expected " +
                               std::to_string(kFormatVersion));
  const auto id_len = r.value<std::uint64_t>();
  if (id_len > (1u << 20)) throw TransitionsFileError(path + ": corrupted header");
  Transitions t;
  t.identity.resize(id_len);
  r.read(t.identity.data(), id_len);
  if (!expected_identity.empty() && t.identity != expected_identity)
    throw TransitionsFileError(path + ": built from a different configuration (identity differs)");
  t.num_nodes = r.value<std::int64_t>();
  t.num_actions = r.value<std::int32_t>();
  if (t.num_nodes <= 0 || t.num_nodes > kMaxNodes || t.num_actions <= 0 || t.num_actions > kMaxActions)
    throw TransitionsFileError(path + ": corrupted header");
  const auto rows = static_cast<std::size_t>(t.num_rows());
  r.array(t.successor, rows * kSimplexVertices);
  r.array(t.weight, rows * kSimplexVertices);
  r.array(t.reward, rows);
  r.array(t.outcome, rows);
  r.finish();
  try {
    t.validate();
  } catch (const std::invalid_argument& e) {
    throw TransitionsFileError(path + ": " + e.what());
  }
  return t;
}

void Transitions::validate() const {
  if (num_nodes <= 0 || num_nodes > kMaxNodes || num_actions <= 0 || num_actions > kMaxActions)
    throw std::invalid_argument("transitions: bad size (" + std::to_string(num_nodes) + " nodes, " +
                                std::to_string(num_actions) + " actions)");
  const auto rows = static_cast<std::size_t>(num_rows());
  if (successor.size() != rows * kSimplexVertices || weight.size() != rows * kSimplexVertices ||
      reward.size() != rows || outcome.size() != rows)
    throw std::invalid_argument("transitions: array sizes do not match " + std::to_string(rows) + " rows");
  for (std::size_t r = 0; r < rows; ++r)
    if (!row_is_valid(&successor[kSimplexVertices * r], &weight[kSimplexVertices * r], reward[r], num_nodes))
      throw std::invalid_argument("transitions: row " + std::to_string(r) +
                                  " has a successor out of range, a weight outside [0, 1] or a "
                                  "non-finite reward");
}

bool row_is_valid(const std::int32_t* successor, const float* weight, double reward, std::int64_t num_nodes) {
  bool ok = std::isfinite(reward);
  if (successor[0] != kFall)
    for (int v = 0; v < kSimplexVertices; ++v)
      ok = ok && successor[v] >= 0 && successor[v] < num_nodes && weight[v] >= 0.0f && weight[v] <= 1.0f;
  return ok;
}

namespace {
void check_node_range(std::int64_t nodes, int actions, std::int64_t first, std::int64_t end) {
  if (first < 0 || first > end || end > nodes || actions <= 0)
    throw std::invalid_argument("nodes [" + std::to_string(first) + ", " + std::to_string(end) +
                                ") are not a range of an MDP of " + std::to_string(nodes) + " nodes x " +
                                std::to_string(actions) + " actions");
}
}  // namespace

void RowBlock::resize(std::int64_t nodes, int actions, std::int64_t first, std::int64_t end) {
  check_node_range(nodes, actions, first, end);
  num_nodes = nodes;
  num_actions = actions;
  first_node = first;
  end_node = end;
  const auto rows = static_cast<std::size_t>((end - first) * actions);
  successor.assign(kSimplexVertices * rows, kFall);
  weight.assign(kSimplexVertices * rows, 0.0f);
  reward.assign(rows, 0.0);
}

RowSpan row_span(const Transitions& T, std::int64_t first_node, std::int64_t end_node) {
  check_node_range(T.num_nodes, T.num_actions, first_node, end_node);
  const std::int64_t r0 = T.row(first_node, 0);
  return {T.num_nodes,
          T.num_actions,
          first_node,
          end_node,
          T.successor.data() + kSimplexVertices * r0,
          T.weight.data() + kSimplexVertices * r0,
          T.reward.data() + r0};
}

}  // namespace cgopt
