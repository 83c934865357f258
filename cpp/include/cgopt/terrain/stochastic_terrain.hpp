#pragma once
/// @file
/// Stochastic terrain: the ground under each next foothold is drawn afresh at every step
/// (Byl & Tedrake, "Metastable Walking Machines", IJRR 2009), so every walker falls eventually
/// and the quantity that matters is the mean first-passage time (docs/metastability.md).
///
/// Two models, each seen from the stance toe at (0, 0) (walking toward +x):
///  - kSlope: ahead of the stance toe the ground is a plane of slope angle ~ N(mean_slope, slope_sd);
///  - kStepHeight: ahead of the stance toe the ground rises (or falls) linearly over `ramp_length`
///    to a height ~ N(0, height_sd), and is flat beyond: the next foothold is locally flat. The
///    ramp (rather than a riser at the stance toe) keeps the ground continuous, so the swing toe's
///    clearance is defined everywhere under both toe-extension readings (docs/model.md): with
///    when_clear the toe extends once it is ahead of the stance toe and above this ground.
/// Behind the stance toe lies the ground the walker came from (a GroundProfile carried from step
/// to step by a walk). For the mesh, the ground behind a node is the previous step's ground with
/// its drawn value v_prev (node_ground_behind): the state is (v_prev, X2, X3, X4), v_prev in the
/// mesh's X1m slot through history_coordinate(). With history_nodes = 1 (the default, the
/// 3-D mesh) v_prev is the mean: the node stands on the reference ground, the plane of mean_slope
/// (kSlope) or level ground (kStepHeight), and the post-collision state of a step is put back on
/// it keeping X2: dropping v_prev is an approximation of the walker on a fresh terrain, measured
/// in docs/metastability.md; history_nodes > 1 keeps it.
///
/// Terrain samples for the transitions: K quadrature points of the standard normal z_k with
/// weights w_k (Gauss-Hermite: exact for polynomials of degree <= 2K - 1; stratified: the
/// conditional means of K equal-probability bins, weights 1/K: the mean is exact, the variance a
/// little low), mapped to mean + sd z_k.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "cgopt/core/enum_names.hpp"
#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/core/units.hpp"
#include "cgopt/terrain/terrain.hpp"

namespace cgopt {

enum class StochasticModel { kSlope, kStepHeight };
template <>
struct EnumNames<StochasticModel> {
  static constexpr std::pair<StochasticModel, const char*> kNames[] = {
      {StochasticModel::kSlope, "slope"}, {StochasticModel::kStepHeight, "step_height"}};
};
inline std::string to_string(StochasticModel model) { return enum_name(model); }

enum class TerrainQuadrature { kGaussHermite, kStratified };
template <>
struct EnumNames<TerrainQuadrature> {
  static constexpr std::pair<TerrainQuadrature, const char*> kNames[] = {
      {TerrainQuadrature::kGaussHermite, "gauss_hermite"}, {TerrainQuadrature::kStratified, "stratified"}};
};
inline std::string to_string(TerrainQuadrature q) { return enum_name(q); }

/// How far behind and ahead of the stance toe a step's ground is kept [m]: more than two legs.
inline constexpr double kStepGroundReach = 4.0;
/// Period of the Terrain that holds one step's ground [m] (the mesh's X1m range): only
/// [-kStepGroundReach, kStepGroundReach] around the stance toe is ever looked at.
inline constexpr double kStepTerrainPeriod = 20.0;

struct StochasticTerrainParams {
  StochasticModel model = StochasticModel::kSlope;
  double mean_slope = -4.0 * kDeg;  ///< [rad], negative downhill
  double slope_sd = 0.5 * kDeg;     ///< [rad]
  double height_sd = 0.01;          ///< [m]
  double ramp_length = 0.1;         ///< [m]
  int samples = 16;                 ///< K terrain samples per (node, action)
  TerrainQuadrature quadrature = TerrainQuadrature::kGaussHermite;
  std::uint64_t seed = 1;  ///< of the Monte Carlo walks' terrain
  int history_nodes = 1;   ///< mesh nodes along the previous step's drawn value (1: the 3-D mesh)

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using P = StochasticTerrainParams;
    visit(&P::model, Field{"model",
                           "what is drawn at each step: slope (of the plane ahead) or step_height "
                           "(of the next foothold, relative to the stance toe)"});
    visit(&P::mean_slope, Field{"mean_slope", "slope: mean slope; negative downhill", "rad"}
                              .strictly_between(-1.2, 1.2)
                              .in_degrees());
    visit(&P::slope_sd,
          Field{"slope_sd", "slope: SD of each step's slope", "rad"}.between(0, 0.5).in_degrees());
    visit(&P::height_sd,
          Field{"height_sd", "step_height: SD of each foothold's height", "m"}.between(0, 0.5));
    visit(&P::ramp_length,
          Field{"ramp_length", "step_height: the ground reaches the foothold's height this far ahead", "m"}
              .strictly_between(0, 1));
    visit(&P::samples,
          Field{"samples", "K terrain samples per (node, action) in the transitions"}.between(1, 256));
    visit(&P::quadrature, Field{"quadrature", "terrain samples: gauss_hermite or stratified"});
    visit(&P::seed,
          Field{"seed", "seed of the Monte Carlo walks (std::mt19937_64)"}.between(0, 9007199254740992.0));
    visit(&P::history_nodes,
          Field{"history_nodes",
                "mesh nodes along the previous step's drawn value, spanning the samples' range "
                "(1: the 3-D mesh on the reference ground)"}
              .between(1, 256));
  }
  /// Throws std::invalid_argument naming a field out of range, or history_nodes > 1 without a
  /// range of samples to span (sd = 0 or samples = 1).
  void validate() const;
  /// The drawn quantity's mean and SD: slope angle [rad] or height [m].
  double mean() const;
  double sd() const;
};

/// One terrain sample: the drawn value (slope angle [rad] or height [m]) and its probability.
struct TerrainSample {
  double value = 0.0;
  double weight = 0.0;
};

/// K points z_k and weights w_k (sum 1) of the standard normal. Throws std::invalid_argument for
/// K < 1.
std::vector<TerrainSample> standard_normal_quadrature(int points, TerrainQuadrature quadrature);
/// The transitions' K samples of the drawn quantity: mean + sd z_k, weights w_k.
std::vector<TerrainSample> terrain_samples(const StochasticTerrainParams& params);
/// One draw of the drawn quantity for a walk.
double draw_terrain_value(const StochasticTerrainParams& params, std::mt19937_64& rng);

/// Ground as a polyline relative to a stance toe at (0, 0): x increasing.
struct GroundProfile {
  std::vector<double> x;
  std::vector<double> h;
  /// Height at x by linear interpolation (constant beyond the ends).
  double height(double at) const;
};

/// The ground ahead of the stance toe, over [0, kStepGroundReach], for a drawn value.
GroundProfile ground_ahead(const StochasticTerrainParams& params, double value);
/// The reference ground behind the stance toe, over [-kStepGroundReach, 0] (mesh nodes stand on it).
GroundProfile reference_ground_behind(const StochasticTerrainParams& params);
/// The ground behind the next stance toe after a heel strike at `foothold_x` (relative to the old
/// stance toe): the old ground (behind, then ahead) seen from the new toe, over [-kStepGroundReach, 0].
GroundProfile ground_behind_after(const GroundProfile& behind, const GroundProfile& ahead, double foothold_x);
/// The mesh's X1m coordinate of a drawn value: 0 .. history_nodes - 1 over the range of the
/// samples (clamped; always 0 with one history node).
double history_coordinate(const StochasticTerrainParams& params, double value);
/// The drawn value of an X1m coordinate (the mean with one history node).
double history_value(const StochasticTerrainParams& params, double coordinate);
/// The ground behind a node whose previous step drew `previous_value` and whose trailing toe is at
/// x2 < 0: ground_behind_after(reference, ground_ahead(previous_value), -x2).
GroundProfile node_ground_behind(const StochasticTerrainParams& params, double previous_value, double x2);

/// One step's ground as a Terrain of period kStepTerrainPeriod with the stance toe at x = 0:
/// `behind` for x in [-kStepGroundReach, 0], `ahead` for x in [0, kStepGroundReach], joined
/// linearly in between (never reached). Both must meet at height 0 at x = 0.
Terrain step_terrain(const GroundProfile& behind, const GroundProfile& ahead);

}  // namespace cgopt
