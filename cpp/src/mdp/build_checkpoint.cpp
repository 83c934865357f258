#include "cgopt/mdp/build_checkpoint.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include <fcntl.h>
#include <unistd.h>

#include "cgopt/core/file_writes.hpp"

#include "binary_io.hpp"
#include "fnv1a.hpp"

namespace cgopt {
namespace fs = std::filesystem;

namespace {
using detail::Input;
using detail::put;
using detail::put_range;

constexpr char kMagic[8] = {'C', 'G', 'O', 'P', 'T', 'C', 'K', 'P'};
constexpr std::uint32_t kFormatVersion = 1;
constexpr std::uint32_t kRecordTag = 0x31434552;  // "REC1"
/// Bytes per row in a record: 5 successors, 5 weights, reward, outcome.
constexpr std::uint64_t kRowBytes =
    kSimplexVertices * (sizeof(std::int32_t) + sizeof(float)) + sizeof(double) + sizeof(std::uint8_t);
constexpr std::uint64_t kRecordOverhead =
    sizeof(std::uint32_t) + 2 * sizeof(std::int64_t) + sizeof(std::uint64_t);

std::string header_bytes(const Transitions& T) {
  std::string buf(kMagic, sizeof kMagic);
  put(buf, kFormatVersion);
  put(buf, static_cast<std::uint64_t>(T.identity.size()));
  buf += T.identity;
  put(buf, static_cast<std::int64_t>(T.num_nodes));
  put(buf, static_cast<std::int32_t>(T.num_actions));
  detail::Fnv1a sum;
  sum.add(buf.data(), buf.size());
  put(buf, sum.h);
  return buf;
}

/// Why the header does not fit T ("" if it does).
std::string check_header(Input& in, const Transitions& T) {
  char magic[8];
  if (!in.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    return "not a cgopt build checkpoint";
  std::uint32_t version = 0;
  std::uint64_t id_len = 0;
  if (!in.value(version) || version != kFormatVersion) return "unknown format version";
  if (!in.value(id_len) || id_len > (1u << 20)) return "corrupted header";
  std::string identity(id_len, '\0');
  std::int64_t nodes = 0;
  std::int32_t actions = 0;
  if (!in.read(identity.data(), id_len) || !in.value(nodes) || !in.value(actions)) return "truncated header";
  const std::uint64_t expected = in.sum();
  std::uint64_t stored = 0;
  if (!in.value(stored)) return "truncated header";
  if (stored != expected) return "header checksum mismatch (corrupted)";
  if (identity != T.identity || nodes != T.num_nodes || actions != T.num_actions)
    return "written for a different configuration (identity differs)";
  return "";
}

/// Reads one record into T and `done`; "" on success, else why it was refused.
std::string read_record(Input& in, Transitions& T, std::vector<std::uint8_t>& done) {
  in.restart_sum();
  std::uint32_t tag = 0;
  std::int64_t first = 0, count = 0;
  if (!in.value(tag) || !in.value(first) || !in.value(count)) return "truncated record";
  if (tag != kRecordTag) return "corrupted record (bad tag)";
  if (first < 0 || count <= 0 || first > T.num_nodes - count) return "corrupted record (bad node range)";
  const auto rows = static_cast<std::uint64_t>(count) * static_cast<std::uint64_t>(T.num_actions);
  if (rows * kRowBytes + sizeof(std::uint64_t) > in.left()) return "truncated record";
  std::vector<std::int32_t> successor;
  std::vector<float> weight;
  std::vector<double> reward;
  std::vector<std::uint8_t> outcome;
  if (!in.array(successor, rows * kSimplexVertices) || !in.array(weight, rows * kSimplexVertices) ||
      !in.array(reward, rows) || !in.array(outcome, rows))
    return "truncated record";
  const std::uint64_t expected = in.sum();
  std::uint64_t stored = 0;
  if (!in.value(stored)) return "truncated record";
  if (stored != expected) return "corrupted record (checksum mismatch)";
  for (std::uint64_t r = 0; r < rows; ++r)
    if (!row_is_valid(&successor[kSimplexVertices * r], &weight[kSimplexVertices * r], reward[r],
                      T.num_nodes))
      return "corrupted record (row out of range)";
  // Only the nodes of T's block are taken (a checkpoint is per rank, so normally all of them).
  const std::int64_t a = std::max(first, T.first_node), b = std::min(first + count, T.end_node);
  if (a >= b) return "";
  const auto A = static_cast<std::size_t>(T.num_actions);
  const auto from = static_cast<std::size_t>(a - first) * A, n = static_cast<std::size_t>(b - a) * A;
  const auto to = static_cast<std::size_t>(T.row(a, 0));
  constexpr std::size_t V = kSimplexVertices;
  std::copy_n(successor.begin() + V * from, V * n, T.successor.begin() + V * to);
  std::copy_n(weight.begin() + V * from, V * n, T.weight.begin() + V * to);
  std::copy_n(reward.begin() + from, n, T.reward.begin() + to);
  std::copy_n(outcome.begin() + from, n, T.outcome.begin() + to);
  std::fill(done.begin() + a, done.begin() + b, std::uint8_t{1});
  return "";
}

void write_new(const std::string& path, const Transitions& T) {
  const std::string header = header_bytes(T);
  try {
    write_file_atomically(path, header);
  } catch (const FileWriteError& e) {
    throw TransitionsFileError(std::string("checkpoint: ") + e.what());
  }
}

}  // namespace

BuildCheckpoint::BuildCheckpoint(std::string path, Transitions& T, std::vector<std::uint8_t>& done,
                                 std::string& message)
    : path_(std::move(path)) {
  done.assign(static_cast<std::size_t>(T.num_nodes), 0);
  std::ostringstream msg;
  std::uint64_t good_end = 0;  // bytes to keep; 0: start a new file
  std::uint64_t size = 0;
  std::error_code ec;
  if (fs::exists(path_, ec)) {
    Input in(path_);
    size = in.size();
    const std::string bad_header = in.is_open() ? check_header(in, T) : "cannot be read";
    if (!bad_header.empty()) {
      msg << "checkpoint " << path_ << " not used (" << bad_header << "); starting over";
    } else {
      good_end = in.position();
      std::int64_t records = 0;
      std::string bad_record;
      while (in.left() > 0) {
        bad_record = read_record(in, T, done);
        if (!bad_record.empty()) break;
        good_end = in.position();
        ++records;
      }
      std::int64_t nodes_done = 0;
      for (std::uint8_t d : done) nodes_done += d;
      msg << "checkpoint " << path_ << ": resuming with " << nodes_done << " of " << T.end_node - T.first_node
          << " nodes done (" << records << " records)";
      if (!bad_record.empty())
        msg << "; " << bad_record << " at byte " << good_end << " and anything after it discarded, "
            << "those nodes are built again";
    }
  } else {
    msg << "checkpoint " << path_ << ": new";
  }
  if (good_end == 0) {
    write_new(path_, T);
  } else if (good_end < size) {
    fs::resize_file(path_, good_end, ec);
    if (ec) throw TransitionsFileError("checkpoint: cannot truncate " + path_ + ": " + ec.message());
  }
  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0)
    throw TransitionsFileError("checkpoint: cannot append to " + path_ + ": " + std::strerror(errno));
  message = msg.str();
}

void BuildCheckpoint::append(const Transitions& T, std::int64_t first, std::int64_t count) {
  const auto row0 = static_cast<std::size_t>(T.row(first, 0));
  const auto rows = static_cast<std::size_t>(count * T.num_actions);
  std::string buf;
  buf.reserve(kRecordOverhead + rows * kRowBytes);
  put(buf, kRecordTag);
  put(buf, first);
  put(buf, count);
  put_range(buf, T.successor, kSimplexVertices * row0, kSimplexVertices * rows);
  put_range(buf, T.weight, kSimplexVertices * row0, kSimplexVertices * rows);
  put_range(buf, T.reward, row0, rows);
  put_range(buf, T.outcome, row0, rows);
  detail::Fnv1a sum;
  sum.add(buf.data(), buf.size());
  put(buf, sum.h);
  try {
    append_or_undo(fd_, path_, buf.data(), buf.size());
  } catch (const FileWriteError& e) {
    throw TransitionsFileError(std::string("checkpoint: ") + e.what());
  }
  ++records_written_;
}

std::uint64_t BuildCheckpoint::bytes_for(std::int64_t nodes, int actions, std::int64_t record_nodes,
                                         std::size_t identity_bytes) {
  const auto n = static_cast<std::uint64_t>(nodes),
             per = static_cast<std::uint64_t>(std::max<std::int64_t>(record_nodes, 1));
  const std::uint64_t header = sizeof kMagic + sizeof kFormatVersion + sizeof(std::uint64_t) +
                               identity_bytes + sizeof(std::int64_t) + sizeof(std::int32_t) +
                               sizeof(std::uint64_t);
  return header + (n + per - 1) / per * kRecordOverhead + n * static_cast<std::uint64_t>(actions) * kRowBytes;
}

BuildCheckpoint::~BuildCheckpoint() {
  if (fd_ >= 0) ::close(fd_);
}

void BuildCheckpoint::remove() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  std::error_code ec;
  fs::remove(path_, ec);
}

}  // namespace cgopt
