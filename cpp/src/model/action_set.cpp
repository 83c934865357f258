#include "cgopt/model/action_set.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "cgopt/core/units.hpp"

namespace cgopt {

std::vector<double> ActionSet::linspace(double lo, double hi, int n) {
  if (n < 1) throw std::invalid_argument("linspace needs n >= 1");
  std::vector<double> v(n);
  for (int i = 0; i < n; ++i) v[i] = n == 1 ? lo : lo + (hi - lo) * i / (n - 1);
  return v;
}

ActionSet ActionSet::paper_default() { return ActionSet{linspace(15 * kDeg, 45 * kDeg, 21), {2.0}}; }

Action ActionSet::action(int index) const {
  if (index < 0 || index >= size()) throw std::out_of_range("action index out of range");
  return Action{alpha_des[index % num_alpha()], impulse[index / num_alpha()]};
}

void ActionSet::validate() const {
  if (alpha_des.empty()) throw std::invalid_argument("actions: at least one alpha_des is needed");
  if (impulse.empty()) throw std::invalid_argument("actions: at least one impulse is needed");
  for (std::size_t i = 0; i < alpha_des.size(); ++i) {
    if (!std::isfinite(alpha_des[i]) || std::abs(alpha_des[i]) >= M_PI)
      throw std::invalid_argument("actions: alpha_des values must be finite with |alpha| < pi rad");
    if (i > 0 && alpha_des[i] <= alpha_des[i - 1])
      throw std::invalid_argument("actions: alpha_des values must be strictly increasing");
  }
  for (std::size_t i = 0; i < impulse.size(); ++i) {
    if (!std::isfinite(impulse[i]) || impulse[i] < 0.0)
      throw std::invalid_argument("actions: impulses must be finite and >= 0");
    if (i > 0 && impulse[i] <= impulse[i - 1])
      throw std::invalid_argument("actions: impulses must be strictly increasing");
  }
  if (size() > 65535) throw std::invalid_argument("actions: at most 65535 actions");
}

std::string ActionSet::describe() const {
  std::ostringstream s;
  s.precision(17);
  s << "alpha_des=";
  for (std::size_t i = 0; i < alpha_des.size(); ++i) s << (i ? "," : "") << alpha_des[i];
  s << ";impulse=";
  for (std::size_t i = 0; i < impulse.size(); ++i) s << (i ? "," : "") << impulse[i];
  return s.str();
}

}  // namespace cgopt
