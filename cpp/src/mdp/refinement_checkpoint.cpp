#include "cgopt/mdp/refinement_checkpoint.hpp"

#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "binary_io.hpp"

namespace cgopt {
namespace {
using detail::Input;

constexpr char kMagic[8] = {'C', 'G', 'O', 'P', 'T', 'R', 'F', 'N'};
constexpr std::uint32_t kFormatVersion = 1;
constexpr std::uint64_t kRowBytes = sizeof(WalkerPoint) + sizeof(double) + sizeof(std::uint8_t);

using Output = detail::ChecksummedWriter;

void write_landings(Output& out, const Landings& l) {
  out.value(static_cast<std::int32_t>(l.num_columns));
  out.value(static_cast<std::int64_t>(l.num_nodes));
  out.array(l.point);
  out.array(l.reward);
  out.array(l.outcome);
}

bool read_landings(Input& in, Landings& l, std::string& why) {
  std::int32_t columns = 0;
  std::int64_t nodes = 0;
  if (!in.value(columns) || !in.value(nodes)) return false;
  if (columns < 0 || nodes < 0 || (nodes > 0 && columns < 1) ||
      (columns > 0 &&
       static_cast<std::uint64_t>(nodes) > in.left() / kRowBytes / static_cast<std::uint64_t>(columns))) {
    why = "rows of an impossible shape";
    return false;
  }
  l.num_columns = columns;
  l.num_nodes = nodes;
  const auto rows = static_cast<std::size_t>(l.num_rows());
  return in.array(l.point, rows) && in.array(l.reward, rows) && in.array(l.outcome, rows);
}

// The rounds' records, kind by kind: their counts, then their other numbers.
constexpr std::uint64_t round_bytes(const MdpRefineRound*) {
  return 7 * sizeof(std::int64_t) + sizeof(std::int32_t) + sizeof(double);
}
constexpr std::uint64_t round_bytes(const ChainRefineRound*) {
  return 7 * sizeof(std::int64_t) + 4 * sizeof(double);
}
template <class Round>
constexpr std::uint64_t kRoundBytes = round_bytes(static_cast<const Round*>(nullptr));

void write_round(Output& out, const MdpRefineRound& r) {
  for (std::int64_t v :
       {r.nodes, r.leaves, r.rows_simulated, r.rows_reweighted, r.marked, r.splits, r.centre_steps})
    out.value(v);
  out.value(static_cast<std::int32_t>(r.solver_iterations));
  out.value(r.seconds);
}

bool read_round(Input& in, MdpRefineRound& r) {
  std::int32_t iterations = 0;
  bool ok = true;
  for (std::int64_t* v :
       {&r.nodes, &r.leaves, &r.rows_simulated, &r.rows_reweighted, &r.marked, &r.splits, &r.centre_steps})
    ok = ok && in.value(*v);
  ok = ok && in.value(iterations) && in.value(r.seconds);
  r.solver_iterations = iterations;
  return ok;
}

void write_round(Output& out, const ChainRefineRound& r) {
  for (std::int64_t v : {r.nodes, r.leaves, r.rows_simulated, r.rows_reweighted, r.rows_renormalised,
                         r.centre_steps, r.splits})
    out.value(v);
  for (double v : {r.mfpt_start, r.mfpt_qsd, r.estimated_error, r.seconds}) out.value(v);
}

bool read_round(Input& in, ChainRefineRound& r) {
  bool ok = true;
  for (std::int64_t* v : {&r.nodes, &r.leaves, &r.rows_simulated, &r.rows_reweighted, &r.rows_renormalised,
                          &r.centre_steps, &r.splits})
    ok = ok && in.value(*v);
  for (double* v : {&r.mfpt_start, &r.mfpt_qsd, &r.estimated_error, &r.seconds}) ok = ok && in.value(*v);
  return ok;
}

/// A refinement's state from what a checkpoint holds (the rest: its result, not saved).
RefinedMdp make_state(VariableMesh mesh, Landings landings, std::vector<MdpRefineRound> rounds) {
  return RefinedMdp{std::move(mesh), std::move(landings), {}, {}, std::move(rounds), "", {}};
}
RefinedChain make_state(VariableMesh mesh, Landings landings, std::vector<ChainRefineRound> rounds) {
  return RefinedChain{std::move(mesh), std::move(landings), {}, {}, {}, 0.0, std::move(rounds), "", {}};
}

template <class State>
std::uint64_t checkpoint_bytes(const State& state, std::size_t identity_bytes) {
  using Round = typename decltype(State::rounds)::value_type;
  const std::uint64_t splits = state.mesh.splits().size();
  const auto rows = static_cast<std::uint64_t>(state.landings.num_rows() + state.centres.steps.num_rows());
  return sizeof kMagic + sizeof(std::uint32_t) + sizeof(std::uint64_t) + identity_bytes +
         sizeof(std::int64_t) + splits * 2 * sizeof(std::int32_t) +
         2 * (sizeof(std::int32_t) + sizeof(std::int64_t)) + rows * kRowBytes + sizeof(std::int64_t) +
         state.centres.centre_of.size() * sizeof(std::int64_t) + sizeof(std::int64_t) +
         (state.rounds.size() + 1) * kRoundBytes<Round> + sizeof(std::uint64_t);
}

template <class State, class Round>
void write_checkpoint(const std::string& path, const std::string& identity, const State& state,
                      const Round& round) {
  Output out(path);
  out.write(kMagic, sizeof kMagic);
  out.value(kFormatVersion);
  out.text(identity);
  const std::vector<VariableMesh::Split> splits = state.mesh.splits();
  out.value(static_cast<std::int64_t>(splits.size()));
  for (const VariableMesh::Split& sp : splits) {
    out.value(sp.box);
    out.value(static_cast<std::int32_t>(sp.dim));
  }
  write_landings(out, state.landings);
  write_landings(out, state.centres.steps);
  out.value(static_cast<std::int64_t>(state.centres.centre_of.size()));
  out.array(state.centres.centre_of);
  out.value(static_cast<std::int64_t>(state.rounds.size()));
  for (const Round& r : state.rounds) write_round(out, r);
  write_round(out, round);
  out.finish();
}
}  // namespace

std::uint64_t refinement_checkpoint_bytes(const RefinedMdp& state, std::size_t identity_bytes) {
  return checkpoint_bytes(state, identity_bytes);
}
std::uint64_t refinement_checkpoint_bytes(const RefinedChain& state, std::size_t identity_bytes) {
  return checkpoint_bytes(state, identity_bytes);
}
void write_refinement_checkpoint(const std::string& path, const std::string& identity,
                                 const RefinedMdp& state, const MdpRefineRound& round) {
  write_checkpoint(path, identity, state, round);
}
void write_refinement_checkpoint(const std::string& path, const std::string& identity,
                                 const RefinedChain& state, const ChainRefineRound& round) {
  write_checkpoint(path, identity, state, round);
}

template <class Checkpoint>
std::optional<Checkpoint> read_refinement_checkpoint(const std::string& path, const std::string& identity,
                                                     const MeshSpec& spec, int columns, std::string& why) {
  using Round = decltype(Checkpoint::round);
  why.clear();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return std::nullopt;
  Input in(path);
  const auto damaged = [&](const std::string& what) {
    why = "damaged (" + what + ")";
    return std::nullopt;
  };
  if (!in.is_open()) return damaged("cannot be read");
  char magic[8];
  std::uint32_t version = 0;
  std::uint64_t id_len = 0;
  if (!in.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    return damaged("not a cgopt refinement checkpoint");
  if (!in.value(version) || version != kFormatVersion) return damaged("another format version");
  if (!in.value(id_len) || id_len > in.left()) return damaged("truncated");
  std::string id(id_len, '\0');
  if (!in.read(id.data(), id.size())) return damaged("truncated");
  if (id != identity) {
    why = "of another configuration";
    return std::nullopt;
  }
  std::int64_t n_splits = 0;
  if (!in.value(n_splits) || n_splits < 0 ||
      static_cast<std::uint64_t>(n_splits) > in.left() / (2 * sizeof(std::int32_t)))
    return damaged("truncated");
  std::vector<VariableMesh::Split> splits(static_cast<std::size_t>(n_splits));
  for (VariableMesh::Split& sp : splits) {
    std::int32_t dim = 0;
    if (!in.value(sp.box) || !in.value(dim)) return damaged("truncated");
    sp.dim = dim;
  }
  Landings landings, centre_steps;
  std::vector<std::int64_t> centre_of;
  std::int64_t boxes = 0, rounds = 0;
  std::string shape;
  if (!read_landings(in, landings, shape) || !read_landings(in, centre_steps, shape))
    return damaged(shape.empty() ? "truncated" : shape);
  for (const Landings* l : {&landings, &centre_steps})
    if (l->num_nodes > 0 && l->num_columns != columns) return damaged("rows of another action count");
  if (!in.value(boxes) || boxes < 0 || static_cast<std::uint64_t>(boxes) > in.left() / sizeof(std::int64_t) ||
      !in.array(centre_of, static_cast<std::size_t>(boxes)))
    return damaged("truncated");
  if (!in.value(rounds) || rounds < 0 || static_cast<std::uint64_t>(rounds) > in.left() / kRoundBytes<Round>)
    return damaged("truncated");
  std::vector<Round> done(static_cast<std::size_t>(rounds));
  Round current;
  for (Round& r : done)
    if (!read_round(in, r)) return damaged("truncated");
  if (!read_round(in, current)) return damaged("truncated");
  const std::uint64_t expected = in.sum();
  std::uint64_t stored = 0;
  if (!in.value(stored) || stored != expected || in.left() != 0) return damaged("checksum");
  std::optional<Checkpoint> out;
  try {
    out.emplace(Checkpoint{
        make_state(VariableMesh::from_splits(spec, splits), std::move(landings), std::move(done)), current});
  } catch (const std::invalid_argument& e) {
    return damaged(e.what());
  }
  auto& s = out->state;
  s.centres.steps = std::move(centre_steps);
  s.centres.centre_of = std::move(centre_of);
  if (s.landings.num_nodes != s.mesh.num_nodes() ||
      static_cast<std::int64_t>(s.centres.centre_of.size()) > s.mesh.num_boxes())
    return damaged("rows that do not cover its tree");
  for (std::int64_t c : s.centres.centre_of)
    if (c < -1 || c >= s.centres.steps.num_nodes) return damaged("a centre step out of range");
  return out;
}

template std::optional<MdpRefineCheckpoint> read_refinement_checkpoint<MdpRefineCheckpoint>(
    const std::string&, const std::string&, const MeshSpec&, int, std::string&);
template std::optional<ChainRefineCheckpoint> read_refinement_checkpoint<ChainRefineCheckpoint>(
    const std::string&, const std::string&, const MeshSpec&, int, std::string&);

}  // namespace cgopt
