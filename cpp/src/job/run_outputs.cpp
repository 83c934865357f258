// The files each kind of run writes into its run folder, and the removal of another run's: a run
// folder reused by a run of another kind (a deterministic MDP, a stochastic chain) or on the other
// mesh (uniform, refined) must not keep files that describe that run beside this one's.
#include <set>
#include <string>
#include <system_error>

#include "pipeline_stages.hpp"

namespace cgopt::detail {
namespace fs = std::filesystem;

namespace {
/// Every run output of every kind (not the config, caches, checkpoints or figures).
constexpr const char* kRunOutputs[] = {"value.npy", "policy.npy", "walking.npy",     "residuals.npy",
                                       "steps.csv", "mfpt.npy",   "qsd.npy",         "fall.npy",
                                       "mfpt.json", "walks.csv",  "mesh_splits.npy", "mesh_nodes.npy"};

std::set<std::string> files_written(const RunOutputs& run) {
  const bool chain = run.kind == RunKind::kChain;
  std::set<std::string> out;
  if (run.solve && chain) {
    out = {"mfpt.npy", "qsd.npy", "fall.npy", "mfpt.json"};
    if (run.policy) out.insert("policy.npy");
    if (run.policy && !run.refined) out.insert("value.npy");  // the refined chain keeps no value
  } else if (run.solve) {
    out = {"value.npy", "policy.npy", "walking.npy", "residuals.npy"};
  }
  if (run.solve && run.refined) out.insert({"mesh_splits.npy", "mesh_nodes.npy"});
  out.insert(chain ? "walks.csv" : "steps.csv");
  return out;
}
}  // namespace

void remove_other_runs_files(const fs::path& dir, const RunOutputs& run) {
  const std::set<std::string> keep = files_written(run);
  std::error_code ec;
  for (const char* name : kRunOutputs)
    if (!keep.count(name)) fs::remove(dir / name, ec);
}

}  // namespace cgopt::detail
