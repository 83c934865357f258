// run_scan (pipeline.hpp): the bisection on the terrain's scale (scale_bisection.hpp), one full run
// per probe.
#include <algorithm>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "cgopt/core/run_files.hpp"
#include "cgopt/core/version.hpp"
#include "cgopt/job/pipeline.hpp"
#include "cgopt/job/scale_bisection.hpp"
#include "cgopt/terrain/terrain_stats.hpp"

#include "pipeline_stages.hpp"

namespace cgopt {
namespace fs = std::filesystem;
using json = nlohmann::json;

std::string run_scan(const Config& c, const RunOptions& opt, std::ostream& log) {
  if (c.terrain.stochastic())
    throw std::invalid_argument(
        "the scan needs a deterministic terrain; [terrain] type = stochastic has none");
  if (opt.processes && opt.processes->size() > 1)
    throw std::invalid_argument("the scan runs in one process; start it without mpirun");
  // The probes lock their own folders and the cache, one after another.
  const detail::RunFolder folder = detail::prepare_run_folder(c, opt, /*uses_cache=*/false);
  const fs::path& dir = folder.dir;
  json probes = json::array();
  std::ostringstream csv;
  csv.precision(10);
  csv << "scale,walks,time,steps,failure,value_max,height_sd,max_to_min,gap_mean,gap_max\n";
  // One probe: a full run at this scale, judged by the trial from the best node.
  auto walks_at = [&](double scale) {
    Config cc = c;
    cc.terrain.family.scale = scale;
    cc.start_from_best_node = true;
    std::ostringstream name;
    name << "scale_" << scale;
    RunOptions o = opt;
    o.output_dir = (dir / "scan" / name.str()).string();
    o.build = o.solve = o.simulate = true;
    o.verbosity = std::max(0, opt.verbosity - 1);
    const json summary = json::parse(run_pipeline(cc, o, log));
    const TerrainStats st = terrain_stats(cc.terrain.build());
    const json& trial = summary["trial"];
    const bool walks = !trial["fell"].get<bool>();
    probes.push_back({{"scale", scale},
                      {"walks", walks},
                      {"time", trial["time"]},
                      {"steps", trial["steps"]},
                      {"failure", trial["failure"]},
                      {"value_max", summary["solve"]["value_max"]},
                      {"height_sd", st.detrended.sd},
                      {"max_to_min", st.detrended.max_to_min},
                      {"gap_mean", st.gap_mean},
                      {"gap_max", st.gap_max}});
    csv << scale << "," << walks << "," << trial["time"].get<double>() << "," << trial["steps"].get<long>()
        << "," << trial["failure"].get<std::string>() << "," << summary["solve"]["value_max"].get<double>()
        << "," << st.detrended.sd << "," << st.detrended.max_to_min << "," << st.gap_mean << "," << st.gap_max
        << "\n";
    if (opt.verbosity > 0)
      log << "scan: scale " << scale << (walks ? " walks" : " falls") << " (" << trial["time"].get<double>()
          << " s)\n";
    return walks;
  };
  const ScaleBracket bracket = bisect_scale(walks_at, c.scan_max_scale, c.scan_iterations);
  json out = {{"cgopt_version", kVersion},
              {"terrain_type", enum_name(c.terrain.type)},
              {"largest_walking_scale", bracket.largest_walking},
              {"first_failing_scale", bracket.first_failing ? json(*bracket.first_failing) : json(nullptr)},
              {"probes", probes}};
  const std::string text = out.dump(2) + "\n";
  write_file_atomically((dir / "scan.csv").string(), csv.str());
  write_file_atomically((dir / "scan.json").string(), text);
  if (opt.verbosity > 0)
    log << "scan: largest walking scale " << bracket.largest_walking << "; run folder " << dir.string()
        << "\n";
  return text;
}

}  // namespace cgopt
