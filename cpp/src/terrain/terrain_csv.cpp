#include "cgopt/terrain/terrain_csv.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "cgopt/core/file_writes.hpp"
#include "cgopt/core/units.hpp"
#include "cgopt/core/utf8.hpp"

namespace cgopt {
namespace {

std::string trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const std::size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

bool is_number(const std::string& text) {
  if (text.empty()) return false;
  std::size_t used = 0;
  try {
    (void)std::stod(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used == text.size();
}

}  // namespace

Terrain terrain_from_csv(const std::string& text, double period, const std::string& source) {
  if (const std::size_t bad = detail::first_bad_utf8(text); bad != std::string::npos)
    throw std::invalid_argument(source + ": line " + detail::line_and_column(text, bad) +
                                ": not UTF-8 text (a NUL byte or an invalid UTF-8 sequence)");
  std::vector<double> xs, hs;
  std::vector<int> knot_line;
  std::vector<Gap> gaps;
  std::vector<Step> steps;
  double grade = 0.0;
  int grade_line = 0;
  std::istringstream in(text);
  std::string raw;
  int line = 0;
  bool seen_record = false;
  auto where = [&](int at) { return source + ":" + std::to_string(at) + ": "; };
  auto error = [&](const std::string& what) { throw std::invalid_argument(where(line) + what); };

  while (std::getline(in, raw)) {
    ++line;
    const std::size_t hash = raw.find('#');
    const std::string body = trim(hash == std::string::npos ? raw : raw.substr(0, hash));
    if (body.empty()) continue;
    const std::vector<std::string> f = split(body);
    auto number = [&](std::size_t i, const char* what) {
      const std::string& t = f[i];
      std::size_t used = 0;
      double v = 0.0;
      try {
        v = std::stod(t, &used);
      } catch (const std::exception&) {
        used = std::string::npos;
      }
      if (used != t.size()) error(std::string("expected a number for ") + what + ", got '" + t + "'");
      if (!std::isfinite(v)) error(std::string(what) + " must be finite, got '" + t + "'");
      return v;
    };
    auto arity = [&](std::size_t n, const char* form) {
      if (f.size() != n)
        error("'" + f[0] + "' takes " + std::to_string(n - 1) + " value(s): " + form + ", got " +
              std::to_string(f.size() - 1));
    };
    const bool first = !seen_record;
    seen_record = true;
    if (is_number(f[0])) {
      if (f.size() != 2) error("a knot is 'x,h' (two numbers), got " + std::to_string(f.size()) + " fields");
      const double x = number(0, "knot x"), h = number(1, "knot h");
      if (!xs.empty() && x == xs.back())
        error("duplicate knot at x = " + f[0] + " (line " + std::to_string(knot_line.back()) +
              " has it too; give a discontinuity as 'step,x,jump')");
      if (!xs.empty() && x < xs.back())
        error("knots are not sorted: x = " + f[0] + " comes after x = " + fmt(xs.back()) + " (line " +
              std::to_string(knot_line.back()) + ")");
      xs.push_back(x);
      hs.push_back(h);
      knot_line.push_back(line);
    } else if (f[0] == "gap") {
      arity(3, "gap,start,end");
      gaps.push_back({number(1, "gap start"), number(2, "gap end")});
      if (!(gaps.back().end > gaps.back().start))
        error("a gap needs start < end, got [" + f[1] + ", " + f[2] + ")");
    } else if (f[0] == "step") {
      arity(3, "step,x,jump");
      steps.push_back({number(1, "step x"), number(2, "step jump")});
    } else if (f[0] == "grade" || f[0] == "grade_deg") {
      arity(2, "grade,dh/dx or grade_deg,degrees");
      if (grade_line) error("a second grade (the first is on line " + std::to_string(grade_line) + ")");
      const double v = number(1, f[0] == "grade" ? "grade" : "grade_deg");
      if (f[0] == "grade_deg" && !(std::abs(v) < 90.0)) error("grade_deg must be in (-90, 90)");
      grade = f[0] == "grade" ? v : std::tan(v * kDeg);
      grade_line = line;
    } else if (first && f.size() == 2 && f[0] == "x" && f[1] == "h") {
      continue;  // header
    } else {
      error("unknown record '" + f[0] +
            "' (expected a knot 'x,h', 'gap,start,end', 'step,x,jump', 'grade,dh/dx' or "
            "'grade_deg,deg')");
    }
  }
  if (xs.empty()) throw std::invalid_argument(source + ": no knots (lines 'x,h') in the file");
  for (std::size_t i = 0; i < xs.size(); ++i) hs[i] -= grade * xs[i];
  try {
    return Terrain::from_knots(xs, hs, period, grade, gaps, steps);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    if (xs.back() == period && what.find("does not close") != std::string::npos)
      throw std::invalid_argument(where(knot_line.back()) + what);
    if (xs.front() != 0.0 && what.find("first knot") != std::string::npos)
      throw std::invalid_argument(where(knot_line.front()) + what);
    throw std::invalid_argument(source + ": " + what);
  }
}

Terrain load_terrain_csv(const std::string& path, double period) {
  // A device or a FIFO (/dev/zero, /dev/stdin) would never end; a huge file is not a terrain.
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw std::invalid_argument(path + ": cannot open the terrain CSV file (no such file)");
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::invalid_argument(path + ": not a regular file (the terrain CSV file)");
  if (std::filesystem::file_size(path, ec) > (std::uintmax_t{64} << 20))
    throw std::invalid_argument(path + ": larger than 64 MB, not a terrain CSV file");
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open the terrain CSV file");
  std::stringstream buf;
  buf << in.rdbuf();
  return terrain_from_csv(buf.str(), period, path);
}

std::string terrain_to_csv(const Terrain& t) {
  std::ostringstream out;
  out << std::setprecision(17);
  out << "# cgopt terrain, period " << t.period() << " m: knots x,h (ground height, grade included)\n";
  out << "x,h\n";
  const double g = t.grade();
  for (std::size_t i = 0; i < t.knot_x().size(); ++i)
    out << t.knot_x()[i] << "," << t.knot_h()[i] + g * t.knot_x()[i] << "\n";
  const double jump0 = !t.steps().empty() && t.steps().front().x == 0.0 ? t.steps().front().jump : 0.0;
  out << t.period() << "," << t.knot_h().front() - jump0 + g * t.period() << "\n";
  for (const Step& s : t.steps()) out << "step," << s.x << "," << s.jump << "\n";
  for (const Gap& gp : t.gaps()) out << "gap," << gp.start << "," << gp.end << "\n";
  if (g != 0.0) out << "grade," << g << "\n";
  return out.str();
}

void save_terrain_csv(const Terrain& terrain, const std::string& path) {
  write_file_atomically(path, terrain_to_csv(terrain));
}

}  // namespace cgopt
