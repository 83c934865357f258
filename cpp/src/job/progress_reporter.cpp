#include "progress_reporter.hpp"

#include <iomanip>
#include <ostream>
#include <sstream>
#include <utility>

#include "stopwatch.hpp"

namespace cgopt::detail {

ProgressReporter::ProgressReporter(std::ostream& log, std::string what, bool bar, int verbosity)
    : log_(log), what_(std::move(what)), bar_(bar), quiet_(verbosity == 0) {}

void ProgressReporter::update(double done, double total, const char* unit) {
  if (quiet_) return;
  const double t = seconds_since(start_);
  if (!bar_ && t - last_line_ < 5.0 && done < total) return;
  last_line_ = t;
  const double rate = t > 0 ? done / t : 0.0;
  const double left = rate > 0 ? (total - done) / rate : 0.0;
  const double frac = total > 0 ? done / total : 1.0;
  std::ostringstream s;
  s << what_ << " " << std::fixed << std::setprecision(1) << 100.0 * frac << "% " << std::setprecision(0)
    << rate << " " << unit << "/s, " << std::setprecision(0) << left << " s left";
  if (bar_) {
    const int width = 30, filled = static_cast<int>(frac * width);
    log_ << "\r[" << std::string(filled, '#') << std::string(width - filled, '.') << "] " << s.str() << "   "
         << std::flush;
  } else {
    log_ << s.str() << "\n" << std::flush;
  }
}

void ProgressReporter::done() {
  if (!quiet_ && bar_) log_ << "\n";
}

}  // namespace cgopt::detail
