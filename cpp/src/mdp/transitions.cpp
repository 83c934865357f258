#include "cgopt/mdp/transitions.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "cgopt/core/file_writes.hpp"
#include "cgopt/core/memory_budget.hpp"
#include "cgopt/core/message.hpp"

#include "binary_io.hpp"
#include "fnv1a.hpp"

namespace cgopt {
namespace {

constexpr char kMagic[8] = {'C', 'G', 'O', 'P', 'T', 'T', 'R', 'N'};
constexpr char kManifestMagic[8] = {'C', 'G', 'O', 'P', 'T', 'S', 'H', 'D'};
// Version 2 adds the node range held; version 1 files hold every node and are still read.
constexpr std::uint32_t kFormatVersion = 2;
constexpr std::uint32_t kManifestVersion = 1;
constexpr std::uint64_t kRowBytes =
    kSimplexVertices * (sizeof(std::int32_t) + sizeof(float)) + sizeof(double) + 1;

namespace fs = std::filesystem;
using detail::Fnv1a;

using Writer = detail::ChecksummedWriter;

/// Writes `path` through a temporary file and a rename (file_writes.hpp), so that `path` is whole
/// or absent; a failed write removes the temporary file and throws TransitionsFileError with the
/// system's reason.
template <class WriteBody>
void write_atomically(const std::string& path, WriteBody&& body) {
  try {
    Writer w(path);
    body(w);
    w.finish();
  } catch (const FileWriteError& e) {
    throw TransitionsFileError(e.what());
  }
}

class Reader {
 public:
  explicit Reader(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) throw TransitionsFileError(path + ": cannot open");
    in_.seekg(0, std::ios::end);
    size_ = static_cast<std::uint64_t>(in_.tellg());
    in_.seekg(0);
  }
  const std::string& path() const { return path_; }
  std::uint64_t size() const { return size_; }
  void read(void* data, std::size_t n) {
    if (consumed_ + n + sizeof(std::uint64_t) > size_) throw TransitionsFileError(path_ + ": truncated");
    in_.read(static_cast<char*>(data), static_cast<std::streamsize>(n));
    if (!in_) throw TransitionsFileError(path_ + ": read error");
    sum_.add(data, n);
    consumed_ += n;
  }
  /// Reads n bytes into the checksum only.
  void skip(std::uint64_t n) {
    std::vector<char> buffer(static_cast<std::size_t>(std::min<std::uint64_t>(n, 1 << 20)));
    for (std::uint64_t left = n; left > 0;) {
      const auto piece = static_cast<std::size_t>(std::min<std::uint64_t>(left, buffer.size()));
      read(buffer.data(), piece);
      left -= piece;
    }
  }
  template <class T>
  T value() {
    T v{};
    read(&v, sizeof v);
    return v;
  }
  std::string text(std::uint64_t max_length) {
    const auto n = value<std::uint64_t>();
    if (n > max_length) throw TransitionsFileError(path_ + ": corrupted header");
    std::string t(n, '\0');
    read(t.data(), n);
    return t;
  }
  /// Of an array of `file_rows` rows of `per_row` elements: skips `before` rows, reads `rows` rows
  /// into `into` and skips the rest.
  template <class T>
  void array_part(std::uint64_t file_rows, std::uint64_t before, std::uint64_t rows, std::size_t per_row,
                  T* into) {
    const std::uint64_t row_bytes = per_row * sizeof(T);
    skip(before * row_bytes);
    read(into, rows * row_bytes);
    skip((file_rows - before - rows) * row_bytes);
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

std::string range_text(std::int64_t first, std::int64_t end) {
  return "[" + std::to_string(first) + ", " + std::to_string(end) + ")";
}

void check_node_range(std::int64_t nodes, int actions, std::int64_t first, std::int64_t end) {
  if (nodes < 0 || first < 0 || first > end || end > nodes || actions <= 0)
    throw std::invalid_argument("nodes " + range_text(first, end) + " are not a range of an MDP of " +
                                std::to_string(nodes) + " nodes x " + std::to_string(actions) + " actions");
}

/// The identity text of a file or manifest header; refused unless it is `expected` (if given).
std::string read_identity(Reader& r, const std::string& expected) {
  std::string identity = r.text(1u << 20);
  if (!expected.empty() && identity != expected)
    throw TransitionsFileError(r.path() + ": built from a different configuration (identity differs)");
  return identity;
}

/// What a transitions file's header says, up to the rows.
struct FileHeader {
  std::string identity;
  std::int64_t nodes = 0, first = 0, end = 0;
  std::int32_t actions = 0;
};

/// Reads the header after the magic; refuses a different identity and sizes out of range.
FileHeader read_header(Reader& r, const std::string& expected_identity) {
  const std::string& path = r.path();
  const auto version = r.value<std::uint32_t>();
  if (version != 1 && version != kFormatVersion)
    throw TransitionsFileError(path + ": format version " + std::to_string(version) + ", expected " +
                               std::to_string(kFormatVersion));
  FileHeader h;
  h.identity = read_identity(r, expected_identity);
  h.nodes = r.value<std::int64_t>();
  h.actions = r.value<std::int32_t>();
  h.first = 0;
  h.end = h.nodes;
  if (version >= 2) {
    h.first = r.value<std::int64_t>();
    h.end = r.value<std::int64_t>();
  }
  if (h.nodes <= 0 || h.nodes > kMaxNodes || h.actions <= 0 || h.actions > kMaxActions || h.first < 0 ||
      h.first > h.end || h.end > h.nodes)
    throw TransitionsFileError(path + ": corrupted header");
  // Before allocating anything: the file must be as long as its header says.
  const std::uint64_t rows =
      static_cast<std::uint64_t>(h.end - h.first) * static_cast<std::uint64_t>(h.actions);
  if (r.size() < rows * kRowBytes) throw TransitionsFileError(path + ": truncated");
  return h;
}

/// Reads the rows of the nodes [first, end) (within the file's [h.first, h.end)) of the open file
/// `r`, whose header `h` is read, into `into` (sized for them, or more), and verifies the whole
/// file's checksum.
void read_rows(Reader& r, const FileHeader& h, std::int64_t first, std::int64_t end, Transitions& into) {
  const std::uint64_t A = static_cast<std::uint64_t>(h.actions);
  const std::uint64_t file_rows = static_cast<std::uint64_t>(h.end - h.first) * A;
  const std::uint64_t before = static_cast<std::uint64_t>(first - h.first) * A;
  const std::uint64_t rows = static_cast<std::uint64_t>(end - first) * A;
  const auto at = static_cast<std::size_t>(into.row(first, 0));
  r.array_part(file_rows, before, rows, kSimplexVertices, into.successor.data() + kSimplexVertices * at);
  r.array_part(file_rows, before, rows, kSimplexVertices, into.weight.data() + kSimplexVertices * at);
  r.array_part(file_rows, before, rows, 1, into.reward.data() + at);
  r.array_part(file_rows, before, rows, 1, into.outcome.data() + at);
  r.finish();
}

/// A manifest's record of one shard.
struct ShardEntry {
  std::int64_t first = 0, end = 0;
  std::string file;
};

/// The rows [first, end) from the shards listed by the manifest `r` (its magic read).
Transitions load_from_shards(Reader& r, const std::string& expected_identity, std::int64_t first,
                             std::int64_t end) {
  const std::string& path = r.path();
  const auto version = r.value<std::uint32_t>();
  if (version != kManifestVersion)
    throw TransitionsFileError(path + ": shard manifest version " + std::to_string(version) + ", expected " +
                               std::to_string(kManifestVersion));
  Transitions T;
  T.identity = read_identity(r, expected_identity);
  const auto nodes = r.value<std::int64_t>();
  const auto actions = r.value<std::int32_t>();
  const auto count = r.value<std::uint32_t>();
  if (nodes <= 0 || nodes > kMaxNodes || actions <= 0 || actions > kMaxActions || count == 0 ||
      count > 1u << 20)
    throw TransitionsFileError(path + ": corrupted manifest");
  std::vector<ShardEntry> shards(count);
  std::int64_t covered = 0;
  for (auto& s : shards) {
    s.first = r.value<std::int64_t>();
    s.end = r.value<std::int64_t>();
    s.file = r.text(4096);
    if (s.first != covered || s.end < s.first || s.end > nodes)
      throw TransitionsFileError(path + ": corrupted manifest (its shards do not tile the nodes)");
    covered = s.end;
  }
  if (covered != nodes)
    throw TransitionsFileError(path + ": corrupted manifest (its shards do not tile the nodes)");
  r.finish();
  if (first < 0) first = 0;
  if (end < 0) end = nodes;
  try {
    T.resize(nodes, actions, first, end);
  } catch (const std::invalid_argument& e) {
    throw TransitionsFileError(path + ": " + e.what());
  }
  const fs::path folder = fs::path(path).parent_path();
  for (const auto& s : shards) {
    const std::int64_t a = std::max(first, s.first), b = std::min(end, s.end);
    if (a >= b) continue;
    Reader shard((folder / s.file).string());
    char magic[8];
    shard.read(magic, sizeof magic);
    if (std::memcmp(magic, kMagic, sizeof kMagic) != 0)
      throw TransitionsFileError(shard.path() + ": not a cgopt transitions file");
    const FileHeader h = read_header(shard, T.identity);
    if (h.nodes != nodes || h.actions != actions || h.first != s.first || h.end != s.end)
      throw TransitionsFileError(shard.path() + ": holds the nodes " + range_text(h.first, h.end) + " of " +
                                 std::to_string(h.nodes) + ", its manifest " + path + " says " +
                                 range_text(s.first, s.end) + " of " + std::to_string(nodes));
    read_rows(shard, h, a, b, T);
  }
  return T;
}
}  // namespace

double Transitions::bytes_for(std::int64_t nodes, int actions) {
  return static_cast<double>(nodes) * static_cast<double>(actions) * static_cast<double>(kRowBytes);
}

namespace {
std::string rows_text(std::int64_t nodes, int actions) {
  return detail::cat("the transitions of ", nodes, " nodes x ", actions, " actions (", kRowBytes,
                     " bytes per row)");
}
}  // namespace

void Transitions::require_memory_for(std::int64_t nodes, int actions) {
  require_memory(bytes_for(nodes, actions), rows_text(nodes, actions));
}

void Transitions::resize(std::int64_t nodes, int actions, std::int64_t first, std::int64_t end) {
  check_node_range(nodes, actions, first, end);
  require_memory_for(end - first, actions);
  num_nodes = nodes;
  num_actions = actions;
  first_node = first;
  end_node = end;
  const auto rows = static_cast<std::size_t>(num_rows());
  try {
    successor.assign(rows * kSimplexVertices, 0);
    weight.assign(rows * kSimplexVertices, 0.0f);
    for (std::size_t r = 0; r < rows; ++r) successor[r * kSimplexVertices] = kFall;
    reward.assign(rows, 0.0);
    outcome.assign(rows, 0);
  } catch (const std::bad_alloc&) {
    *this = Transitions{};
    throw OutOfMemory(
        out_of_memory_message(bytes_for(end - first, actions), rows_text(end - first, actions)));
  }
}

std::size_t Transitions::memory_bytes() const {
  return successor.size() * sizeof(std::int32_t) + weight.size() * sizeof(float) +
         reward.size() * sizeof(double) + outcome.size();
}

std::uint64_t Transitions::file_bytes() const {
  return sizeof kMagic + sizeof kFormatVersion + sizeof(std::uint64_t) + identity.size() +
         sizeof(std::int64_t) + sizeof(std::int32_t) + 2 * sizeof(std::int64_t) +
         static_cast<std::uint64_t>(num_rows()) * kRowBytes + sizeof(std::uint64_t);
}

void Transitions::save(const std::string& path) const {
  try {
    const fs::path folder = fs::path(path).parent_path();
    require_free_space(folder.string(), file_bytes(), "the transitions file " + path);
  } catch (const FileWriteError& e) {
    throw TransitionsFileError(e.what());
  }
  write_atomically(path, [&](Writer& w) {
    w.write(kMagic, sizeof kMagic);
    w.value(kFormatVersion);
    w.text(identity);
    w.value(static_cast<std::int64_t>(num_nodes));
    w.value(static_cast<std::int32_t>(num_actions));
    w.value(static_cast<std::int64_t>(first_node));
    w.value(static_cast<std::int64_t>(end_node));
    w.array(successor);
    w.array(weight);
    w.array(reward);
    w.array(outcome);
  });
}

std::string shard_path(const std::string& path, int rank, int ranks) {
  return path + ".shard." + std::to_string(rank) + "of" + std::to_string(ranks);
}

void save_shard_manifest(const std::string& path, const std::string& identity, std::int64_t num_nodes,
                         int num_actions, const std::vector<std::int64_t>& ranges,
                         const std::vector<std::string>& shards) {
  bool tiles = ranges.size() == shards.size() + 1 && !shards.empty() && ranges.front() == 0 &&
               ranges.back() == num_nodes;
  for (std::size_t s = 0; tiles && s < shards.size(); ++s) tiles = ranges[s] <= ranges[s + 1];
  if (!tiles)
    throw std::invalid_argument("save_shard_manifest: " + std::to_string(shards.size()) +
                                " shards need as many ascending node ranges covering [0, " +
                                std::to_string(num_nodes) + ")");
  write_atomically(path, [&](Writer& w) {
    w.write(kManifestMagic, sizeof kManifestMagic);
    w.value(kManifestVersion);
    w.text(identity);
    w.value(static_cast<std::int64_t>(num_nodes));
    w.value(static_cast<std::int32_t>(num_actions));
    w.value(static_cast<std::uint32_t>(shards.size()));
    for (std::size_t s = 0; s < shards.size(); ++s) {
      w.value(static_cast<std::int64_t>(ranges[s]));
      w.value(static_cast<std::int64_t>(ranges[s + 1]));
      w.text(fs::path(shards[s]).filename().string());
    }
  });
}

Transitions Transitions::load(const std::string& path, const std::string& expected_identity,
                              std::int64_t first, std::int64_t end) {
  Reader r(path);
  char magic[8];
  r.read(magic, sizeof magic);
  Transitions t;
  if (std::memcmp(magic, kManifestMagic, sizeof kManifestMagic) == 0) {
    t = load_from_shards(r, expected_identity, first, end);
  } else {
    if (std::memcmp(magic, kMagic, sizeof kMagic) != 0)
      throw TransitionsFileError(path + ": not a cgopt transitions file");
    const FileHeader h = read_header(r, expected_identity);
    if (first < 0) first = h.first;
    if (end < 0) end = h.end;
    if (first < h.first || end > h.end || first > end)
      throw TransitionsFileError(path + ": holds the nodes " + range_text(h.first, h.end) + ", not " +
                                 range_text(first, end));
    t.resize(h.nodes, h.actions, first, end);
    t.identity = h.identity;
    read_rows(r, h, first, end, t);
  }
  try {
    t.validate();
  } catch (const std::invalid_argument& e) {
    throw TransitionsFileError(path + ": " + e.what());
  }
  return t;
}

void Transitions::validate() const {
  if (num_nodes <= 0 || num_nodes > kMaxNodes || num_actions <= 0 || num_actions > kMaxActions ||
      first_node < 0 || first_node > end_node || end_node > num_nodes)
    throw std::invalid_argument("transitions: bad size (" + std::to_string(num_nodes) + " nodes, " +
                                std::to_string(num_actions) + " actions, rows of the nodes " +
                                range_text(first_node, end_node) + ")");
  const auto rows = static_cast<std::size_t>(num_rows());
  if (successor.size() != rows * kSimplexVertices || weight.size() != rows * kSimplexVertices ||
      reward.size() != rows || outcome.size() != rows)
    throw std::invalid_argument("transitions: array sizes do not match " + std::to_string(rows) + " rows");
  for (std::size_t r = 0; r < rows; ++r)
    if (!row_is_valid(&successor[kSimplexVertices * r], &weight[kSimplexVertices * r], reward[r], num_nodes))
      throw std::invalid_argument("transitions: row " + std::to_string(first_node * num_actions + r) +
                                  " has a successor out of range, a weight outside [0, 1] or a "
                                  "non-finite reward");
}

void Transitions::require_whole(const char* who) const {
  if (!whole())
    throw std::invalid_argument(std::string(who) + ": needs the rows of every node; these transitions hold " +
                                "the nodes " + range_text(first_node, end_node) + " of " +
                                std::to_string(num_nodes) + " (one rank's block)");
}

Transitions policy_rows(const Transitions& T, const std::vector<std::int32_t>& policy) {
  if (static_cast<std::int64_t>(policy.size()) != T.end_node - T.first_node)
    throw std::invalid_argument("policy_rows: " + std::to_string(policy.size()) + " actions for the " +
                                std::to_string(T.end_node - T.first_node) + " nodes of the block");
  Transitions P;
  P.resize(T.num_nodes, 1, T.first_node, T.end_node);
  for (std::int64_t k = T.first_node; k < T.end_node; ++k) {
    const std::int32_t a = policy[static_cast<std::size_t>(k - T.first_node)];
    if (a < 0 || a >= T.num_actions)
      throw std::invalid_argument("policy_rows: action " + std::to_string(a) + " of node " +
                                  std::to_string(k) + " is not in [0, " + std::to_string(T.num_actions) +
                                  ")");
    const std::int64_t from = T.row(k, a), to = P.row(k, 0);
    std::copy_n(&T.successor[kSimplexVertices * from], kSimplexVertices, &P.successor[kSimplexVertices * to]);
    std::copy_n(&T.weight[kSimplexVertices * from], kSimplexVertices, &P.weight[kSimplexVertices * to]);
    P.reward[to] = T.reward[from];
    P.outcome[to] = T.outcome[from];
  }
  return P;
}

bool row_is_valid(const std::int32_t* successor, const float* weight, double reward, std::int64_t num_nodes) {
  bool ok = std::isfinite(reward);
  if (successor[0] != kFall)
    for (int v = 0; v < kSimplexVertices; ++v)
      ok = ok && successor[v] >= 0 && successor[v] < num_nodes && weight[v] >= 0.0f && weight[v] <= 1.0f;
  return ok;
}

RowSpan row_span(const Transitions& T, std::int64_t first_node, std::int64_t end_node) {
  if (first_node < T.first_node || first_node > end_node || end_node > T.end_node)
    throw std::invalid_argument("row_span: nodes " + range_text(first_node, end_node) +
                                " are not within the transitions' " + range_text(T.first_node, T.end_node));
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
