#pragma once
/// @file
/// The MDP in PETSc's binary format, for PETSc-based solvers (madupite, petsc4py's Mat.load and
/// Vec.load, PETSc's own PetscBinaryIO.py): docs/petsc_export.md.
///
/// Written into a folder, each file through a temporary name and a rename:
///   transitions.petsc  Mat, (S A) x S with S = nodes + 1: row s A + a holds the probabilities of
///                      action a from state s; state `nodes` is the absorbing fall state (every
///                      action stays there), so every row sums to 1 (to rounding);
///   reward.petsc       Mat, S x A: the expected reward (distance [m]) of each state and action,
///                      0 in the fall state (a solver that minimises costs takes its negative);
///   mdp.json           the sizes, the layout, the discount and the transitions' identity.
/// PETSc's binary format: big-endian, 32-bit indices (Debian's PETSc), float64 values; a Mat is
/// MAT_FILE_CLASSID, rows, columns, nonzeros, the row lengths, the column indices, the values.

#include <string>

#include "cgopt/mdp/stochastic/stochastic_mdp.hpp"
#include "cgopt/mdp/transitions.hpp"

namespace cgopt {

/// Writes `mdp` (a merged stochastic MDP) into `folder` (created). `gamma` goes into mdp.json.
/// Throws std::invalid_argument if a size exceeds PETSc's 32-bit indices, std::runtime_error if a
/// file cannot be written.
void export_petsc_mdp(const StochasticMdp& mdp, const std::string& folder, double gamma,
                      const std::string& identity = "");

/// The deterministic transitions as the same MDP (each row's barycentric weights renormalised to
/// sum to 1 in double).
void export_petsc_mdp(const Transitions& transitions, const std::string& folder, double gamma);

}  // namespace cgopt
