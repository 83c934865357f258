#pragma once
/// @file
/// The stages of run_pipeline (pipeline.hpp), one function each, and the run folder they share.
/// Each stage writes its files into the run folder `dir` and its part of summary.json into
/// `summary`; `log` gets what RunOptions::verbosity asks for.

#include <filesystem>
#include <iosfwd>
#include <memory>

#include <nlohmann/json.hpp>

#include "cgopt/config.hpp"
#include "cgopt/controllers.hpp"
#include "cgopt/pipeline.hpp"
#include "cgopt/terrain.hpp"
#include "cgopt/transitions.hpp"

namespace cgopt::detail {

/// The run folder (RunOptions::output_dir, else the configuration's), created, with
/// config.resolved.ini written into it.
std::filesystem::path prepare_run_folder(const Config& c, const RunOptions& opt);

/// Build: the transitions from the cache file when its identity matches, else built (only if
/// `may_build`; else std::runtime_error) with a checkpoint and cached. summary["transitions"]:
/// where they came from, timings, size and outcome counts.
Transitions transitions_stage(const Config& c, const Terrain& terrain, const RunOptions& opt,
                              const std::filesystem::path& dir, std::ostream& log, nlohmann::json& summary,
                              bool may_build);

/// Solve: value iteration on T -> value.npy, policy.npy, walking.npy, residuals.npy;
/// summary["solve"]. Returns the policy table the controllers use.
std::shared_ptr<PolicyTable> solve_stage(const Config& c, const Transitions& T, const RunOptions& opt,
                                         const std::filesystem::path& dir, std::ostream& log,
                                         nlohmann::json& summary);

/// Simulate: the configured trial -> steps.csv; summary["trial"]. `table` is the solved policy
/// (null if the controller needs none and the trial starts from [initial]).
void simulate_stage(const Config& c, const Terrain& terrain, const std::shared_ptr<const PolicyTable>& table,
                    const RunOptions& opt, const std::filesystem::path& dir, std::ostream& log,
                    nlohmann::json& summary);

}  // namespace cgopt::detail
