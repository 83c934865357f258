#include "cgopt/terrain/stochastic_terrain.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>
#include <boost/math/distributions/normal.hpp>

namespace cgopt {

void StochasticTerrainParams::validate() const {
  validate_fields(*this, "stochastic");
  if (history_nodes > 1 && (sd() == 0.0 || samples < 2))
    throw std::invalid_argument("stochastic.history_nodes = " + std::to_string(history_nodes) +
                                " needs a range of samples to span: sd > 0 and samples >= 2");
}

double StochasticTerrainParams::mean() const { return model == StochasticModel::kSlope ? mean_slope : 0.0; }
double StochasticTerrainParams::sd() const { return model == StochasticModel::kSlope ? slope_sd : height_sd; }

std::vector<TerrainSample> standard_normal_quadrature(int points, TerrainQuadrature quadrature) {
  if (points < 1)
    throw std::invalid_argument("terrain samples: need at least 1 point, got " + std::to_string(points));
  std::vector<TerrainSample> out(points);
  if (quadrature == TerrainQuadrature::kGaussHermite) {
    // Golub-Welsch: the nodes are the eigenvalues of the Jacobi matrix of the probabilists'
    // Hermite polynomials (off-diagonal sqrt(k)); the weights are the squared first components.
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(points, points);
    for (int k = 1; k < points; ++k) J(k, k - 1) = J(k - 1, k) = std::sqrt(static_cast<double>(k));
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(J);
    double total = 0.0;
    for (int k = 0; k < points; ++k) {
      out[k].value = eig.eigenvalues()[k];
      out[k].weight = eig.eigenvectors()(0, k) * eig.eigenvectors()(0, k);
      total += out[k].weight;
    }
    for (TerrainSample& s : out) s.weight /= total;  // exactly 1 to rounding
    // Symmetric nodes exactly symmetric (the eigen solver leaves ~1e-16 asymmetry).
    for (int k = 0; k < points / 2; ++k) {
      const double z = 0.5 * (out[points - 1 - k].value - out[k].value);
      const double w = 0.5 * (out[points - 1 - k].weight + out[k].weight);
      out[k] = {-z, w};
      out[points - 1 - k] = {z, w};
    }
    if (points % 2 == 1) out[points / 2].value = 0.0;
    return out;
  }
  // Stratified: bin k spans the probabilities [k/K, (k+1)/K]; its conditional mean is
  // K (phi(a) - phi(b)) for the bin's ends a < b.
  const boost::math::normal normal;
  auto phi = [](double z) { return std::isfinite(z) ? std::exp(-0.5 * z * z) / std::sqrt(2.0 * M_PI) : 0.0; };
  auto edge = [&](int k) {
    if (k == 0) return -HUGE_VAL;
    if (k == points) return HUGE_VAL;
    return boost::math::quantile(normal, static_cast<double>(k) / points);
  };
  for (int k = 0; k < points; ++k) {
    out[k].value = points * (phi(edge(k)) - phi(edge(k + 1)));
    out[k].weight = 1.0 / points;
  }
  for (int k = 0; k < points / 2; ++k) {
    const double z = 0.5 * (out[points - 1 - k].value - out[k].value);
    out[k].value = -z;
    out[points - 1 - k].value = z;
  }
  if (points % 2 == 1) out[points / 2].value = 0.0;
  return out;
}

std::vector<TerrainSample> terrain_samples(const StochasticTerrainParams& p) {
  p.validate();
  std::vector<TerrainSample> out = standard_normal_quadrature(p.samples, p.quadrature);
  for (TerrainSample& s : out) s.value = p.mean() + p.sd() * s.value;
  return out;
}

double draw_terrain_value(const StochasticTerrainParams& p, std::mt19937_64& rng) {
  // std::normal_distribution's algorithm is implementation-defined; this Box-Muller form is the
  // same everywhere, so a seed means the same terrain on every machine.
  constexpr double kUnit = 1.0 / 9007199254740992.0;  // 2^-53
  const double u1 = (static_cast<double>(rng() >> 11) + 0.5) * kUnit;
  const double u2 = static_cast<double>(rng() >> 11) * kUnit;
  const double z = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  return p.mean() + p.sd() * z;
}

namespace {
/// The range history_coordinate() spans: the lowest and highest sample, mean + sd z for the
/// extreme nodes z = -z_max, z_max (exactly symmetric). z_max is cached per thread: this sits in
/// the walks' step loop, and the nodes cost an eigen-decomposition.
std::pair<double, double> history_range(const StochasticTerrainParams& p) {
  thread_local int cached_points = 0;
  thread_local TerrainQuadrature cached_quadrature = TerrainQuadrature::kGaussHermite;
  thread_local double z_max = 0.0;
  if (cached_points != p.samples || cached_quadrature != p.quadrature) {
    z_max = standard_normal_quadrature(p.samples, p.quadrature).back().value;
    cached_points = p.samples;
    cached_quadrature = p.quadrature;
  }
  return {p.mean() + p.sd() * -z_max, p.mean() + p.sd() * z_max};
}
}  // namespace

namespace {
/// The entry points that take a drawn value or a coordinate refuse NaN and infinities.
void require_finite(const char* who, const char* what, double v) {
  if (!std::isfinite(v))
    throw std::invalid_argument(std::string(who) + ": " + what + " must be finite, got " + std::to_string(v));
}
}  // namespace

double history_coordinate(const StochasticTerrainParams& p, double value) {
  require_finite("history_coordinate", "the drawn value", value);
  if (p.history_nodes == 1) return 0.0;
  const auto [lo, hi] = history_range(p);
  return std::clamp((value - lo) / (hi - lo), 0.0, 1.0) * (p.history_nodes - 1);
}

double history_value(const StochasticTerrainParams& p, double coordinate) {
  require_finite("history_value", "the coordinate", coordinate);
  if (p.history_nodes == 1) return p.mean();
  const auto [lo, hi] = history_range(p);
  return lo + (hi - lo) * coordinate / (p.history_nodes - 1);
}

GroundProfile node_ground_behind(const StochasticTerrainParams& p, double previous_value, double x2) {
  return ground_behind_after(reference_ground_behind(p), ground_ahead(p, previous_value), -x2);
}

double GroundProfile::height(double at) const {
  require_finite("GroundProfile.height", "x", at);
  if (at <= x.front()) return h.front();
  if (at >= x.back()) return h.back();
  const auto i = static_cast<std::size_t>(std::upper_bound(x.begin(), x.end(), at) - x.begin());
  const double t = (at - x[i - 1]) / (x[i] - x[i - 1]);
  return h[i - 1] + t * (h[i] - h[i - 1]);
}

GroundProfile ground_ahead(const StochasticTerrainParams& p, double value) {
  require_finite("ground_ahead", "the drawn value", value);
  constexpr double r = kStepGroundReach;
  if (p.model == StochasticModel::kSlope) return {{0.0, r}, {0.0, r * std::tan(value)}};
  return {{0.0, p.ramp_length, r}, {0.0, value, value}};
}

GroundProfile reference_ground_behind(const StochasticTerrainParams& p) {
  constexpr double r = kStepGroundReach;
  if (p.model == StochasticModel::kSlope) return {{-r, 0.0}, {-r * std::tan(p.mean_slope), 0.0}};
  return {{-r, 0.0}, {0.0, 0.0}};
}

GroundProfile ground_behind_after(const GroundProfile& behind, const GroundProfile& ahead,
                                  double foothold_x) {
  if (!(foothold_x > 0.0 && foothold_x < kStepGroundReach))
    throw std::invalid_argument("ground_behind_after: the foothold must lie in (0, " +
                                std::to_string(kStepGroundReach) + ") m ahead, got " +
                                std::to_string(foothold_x));
  GroundProfile whole = behind;  // behind ends at x = 0, ahead starts there
  whole.x.insert(whole.x.end(), ahead.x.begin() + 1, ahead.x.end());
  whole.h.insert(whole.h.end(), ahead.h.begin() + 1, ahead.h.end());
  const double y = whole.height(foothold_x);
  const double from = foothold_x - kStepGroundReach;
  GroundProfile out;
  out.x.push_back(-kStepGroundReach);
  out.h.push_back(whole.height(from) - y);
  for (std::size_t i = 0; i < whole.x.size(); ++i)
    if (whole.x[i] > from && whole.x[i] < foothold_x) {
      out.x.push_back(whole.x[i] - foothold_x);
      out.h.push_back(whole.h[i] - y);
    }
  out.x.push_back(0.0);
  out.h.push_back(0.0);
  return out;
}

Terrain step_terrain(const GroundProfile& behind, const GroundProfile& ahead) {
  constexpr double P = kStepTerrainPeriod;
  if (behind.x.empty() || ahead.x.empty() || behind.x.back() != 0.0 || ahead.x.front() != 0.0 ||
      behind.h.back() != 0.0 || ahead.h.front() != 0.0)
    throw std::invalid_argument("step_terrain: the grounds behind and ahead must meet at (0, 0)");
  if (behind.x.front() < -kStepGroundReach || ahead.x.back() > kStepGroundReach)
    throw std::invalid_argument("step_terrain: ground beyond the reach of " +
                                std::to_string(kStepGroundReach) + " m");
  std::vector<double> xs(ahead.x), hs(ahead.h);
  for (std::size_t i = 0; i + 1 < behind.x.size(); ++i) {  // x = 0 is the closing knot at P
    xs.push_back(P + behind.x[i]);
    hs.push_back(behind.h[i]);
  }
  return Terrain::from_knots(std::move(xs), std::move(hs), P);
}

}  // namespace cgopt
