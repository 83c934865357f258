// The parameter descriptions (parameter_fields.hpp) are the one place a field's name, range and
// unit are written: the INI keys, validate() and the text forms all follow them.
#include <string>

#include <gtest/gtest.h>

#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/job/config.hpp"

#include "test_helpers.hpp"

namespace cgopt {
namespace {

std::string config_error(const std::string& text) {
  try {
    Config::parse(text, "c.ini");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string invalid_argument_of(const std::function<void()>& f) {
  return test_support::invalid_argument_message(f);
}

TEST(ParameterFields, TheIniKeyAndValidateAllowTheSameRange) {
  // rtol = 1 once passed the key's check and was refused later by validate(), without a line.
  EXPECT_NE(config_error("[integrator]\nrtol = 1\n")
                .find("c.ini:2: [integrator] rtol: value 1 out of range; allowed: (0, 1)"),
            std::string::npos);
  IntegratorParams p;
  p.rtol = 1.0;
  EXPECT_NE(invalid_argument_of([&] {
              p.validate();
            }).find("integrator.rtol: value 1 out of range; allowed: (0, 1)"),
            std::string::npos);
  p.rtol = 0.5;
  EXPECT_NO_THROW(p.validate());
  EXPECT_EQ(config_error("[integrator]\nrtol = 0.5\n"), "");
}

TEST(ParameterFields, NonFiniteValuesAreRefusedEverywhere) {
  ModelParams m;
  m.g = std::nan("");
  EXPECT_NE(invalid_argument_of([&] { m.validate(); }).find("model.g"), std::string::npos);
  EXPECT_NE(config_error("[model]\ng = inf\n").find("expected a finite number"), std::string::npos);
}

TEST(ParameterFields, TextFormsReadBackExactly) {
  const Field f{"x", "a number"};
  for (const double v : {0.1, 1.0 / 3.0, 5e-8, -2.5e300, 100000.0})
    EXPECT_EQ(parse_field<double>(field_text(v, f), f), v) << field_text(v, f);
  EXPECT_EQ(field_text(100000.0, f), "100000");
  const Field n = Field{"n", "a count"}.between(2, 10);
  EXPECT_EQ(parse_field<int>("7", n), 7);
  EXPECT_NE(invalid_argument_of([&] { parse_field<int>("7.5", n); }).find("expected an integer"),
            std::string::npos);
  EXPECT_NE(invalid_argument_of([&] { parse_field<int>("11", n); }).find("allowed: 2 to 10"),
            std::string::npos);
  const Field e{"toe_off", "model"};
  EXPECT_EQ(parse_field<ToeOffModel>(field_text(ToeOffModel::kUnchecked, e), e), ToeOffModel::kUnchecked);
  const Field b = Field{"start", "where"}.words("given", "best_node");
  EXPECT_EQ(field_text(true, b), "best_node");
  EXPECT_FALSE(parse_field<bool>("given", b));
  EXPECT_NE(invalid_argument_of([&] { parse_field<bool>("yes", b); }).find("allowed: given, best_node"),
            std::string::npos);
}

TEST(ParameterFields, AnglesAreWrittenInDegreesAndStoredInRadians) {
  const Config c = Config::parse("[action]\nalpha_des_deg = 30\n");
  EXPECT_DOUBLE_EQ(c.action.alpha_des, 30.0 * M_PI / 180.0);
  EXPECT_NE(c.to_ini().find("alpha_des_deg = 30 "), std::string::npos);
  EXPECT_NE(
      config_error("[action]\nalpha_des_deg = 180\n").find("value 180 out of range; allowed: (-180, 180)"),
      std::string::npos);
}

TEST(ParameterFields, EveryKeyRoundTripsThroughTheIniText) {
  const Config c = Config::parse(
      "[model]\ntoe_extension = at_vertical\nm = 3.25\n[integrator]\nkind = cvode\nmax_internal_steps = 500\n"
      "[trial]\nstart = best_node\nmax_steps = 12\n[terrain]\ntype = rough\nseed = 7\n");
  const std::string ini = c.to_ini();
  EXPECT_EQ(Config::parse(ini).to_ini(), ini);
  EXPECT_EQ(c.model.toe_extension, ToeExtension::kAtVertical);
  EXPECT_EQ(c.simulator.integrator.max_internal_steps, 500);
  EXPECT_TRUE(c.start_from_best_node);
  EXPECT_EQ(c.trial.max_steps, 12);
  EXPECT_EQ(c.terrain.family.seed, 7u);
}

TEST(ParameterFields, TheIdentityTextListsEveryField) {
  const std::string s = fields_text(ModelParams{});
  EXPECT_EQ(s, "m=2 mh=2 a=0.5 b=0.5 g=9.81 toe_extension=when_clear toe_off=sequential");
}

TEST(ParameterFields, ExecutionSettingsAreNotConfigurationKeys) {
  // [solver] threads is cg_solve's --threads, not part of the configuration.
  EXPECT_NE(config_error("[solver]\nthreads = 2\n").find("unknown key 'threads'"), std::string::npos);
}

}  // namespace
}  // namespace cgopt
