#pragma once
/// @file
/// The checkpoint of a refinement, of a deterministic MDP (refine_mdp, mdp_refinement.hpp) or of a
/// walker's stochastic chain (refine_walker_chain, chain_refinement.hpp): one file holding what
/// the refinement has stepped, so that an interrupted or killed refinement resumes in the round it
/// stopped in instead of starting over.
///
/// Layout (native byte order, as the build checkpoint's):
///   "CGOPTRFN", u32 format, u64 identity length, identity text,
///   i64 splits, then per split i32 box, i32 dim (the tree: VariableMesh::from_splits),
///   the landings and the centre steps, each: i32 columns, i64 nodes, then per row 4 x f64 point,
///   array by array f64 reward and u8 outcome; i64 boxes, then per box i64 centre node,
///   i64 rounds, then per finished round and for the round in progress its record: an MDP's
///   i64 nodes, leaves, rows simulated, rows re-weighted, marked, splits, centre steps, i32 solver
///   iterations, f64 seconds; a chain's i64 nodes, leaves, rows simulated, re-weighted and
///   renormalised, centre steps, splits, f64 MFPT at the start, MFPT of the QSD, estimated error,
///   seconds;
///   u64 FNV-1a checksum of every byte before it.
/// Which of the two a file holds is part of its identity (the caller's: the problem it refines).
/// It is written whole under a temporary name and renamed into place (file_writes.hpp), so it is
/// the last whole save or absent. Read back only if its identity is the refinement's (the
/// problem, the mesh, the criterion and its parameters, the solver) and every check passes.

#include <optional>
#include <string>

#include "cgopt/mdp/mdp_refinement.hpp"
#include "cgopt/mdp/stochastic/chain_refinement.hpp"

namespace cgopt {

/// Writes `state`'s tree, landings, centre steps and rounds and `round` (in progress) to `path`
/// atomically. Throws FileWriteError naming the file and the system's reason.
void write_refinement_checkpoint(const std::string& path, const std::string& identity,
                                 const RefinedMdp& state, const MdpRefineRound& round);
void write_refinement_checkpoint(const std::string& path, const std::string& identity,
                                 const RefinedChain& state, const ChainRefineRound& round);

/// The file's size [bytes] for `state` and an identity of `identity_bytes` bytes.
std::uint64_t refinement_checkpoint_bytes(const RefinedMdp& state, std::size_t identity_bytes);
std::uint64_t refinement_checkpoint_bytes(const RefinedChain& state, std::size_t identity_bytes);

/// The checkpoint at `path` (MdpRefineCheckpoint or ChainRefineCheckpoint) if it is a whole
/// checkpoint of `identity` on a tree over `spec` with rows of `columns` columns; else nothing,
/// with `why` saying what was found ("" if there is no file; "of another configuration";
/// "damaged (...)": cut short, a checksum, shape or tree that does not hold).
template <class Checkpoint = MdpRefineCheckpoint>
std::optional<Checkpoint> read_refinement_checkpoint(const std::string& path, const std::string& identity,
                                                     const MeshSpec& spec, int columns, std::string& why);

}  // namespace cgopt
