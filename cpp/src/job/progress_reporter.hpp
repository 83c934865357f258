#pragma once
/// @file
/// Progress of a long loop on a log stream: a redrawn bar on a terminal, a plain line every few
/// seconds otherwise (cg_solve's transition build).

#include <chrono>
#include <iosfwd>
#include <string>

namespace cgopt::detail {

class ProgressReporter {
 public:
  /// Reports on `log` as `what`; `bar`: a bar redrawn in place (a terminal); verbosity 0: nothing.
  ProgressReporter(std::ostream& log, std::string what, bool bar, int verbosity);
  /// `done` of `total` units (named `unit` in the rate) are done.
  void update(double done, double total, const char* unit);
  /// Ends the bar's line.
  void done();

 private:
  std::ostream& log_;
  std::string what_;
  bool bar_, quiet_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  double last_line_ = -1e9;
};

}  // namespace cgopt::detail
