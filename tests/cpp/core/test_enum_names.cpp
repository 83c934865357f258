// Name tables of the enumerations (enum_names.hpp): round trips, deprecated aliases, the terrain
// types built on the families' table, and the configuration's warning for a deprecated name.
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "cgopt/core/enum_names.hpp"
#include "cgopt/job/config.hpp"
#include "cgopt/job/terrain_type.hpp"
#include "cgopt/mdp/value_iteration.hpp"
#include "cgopt/terrain/terrain_families.hpp"

namespace cgopt {
namespace {

TEST(EnumNames, EveryNameReadsBackAsItsValue) {
  for (const std::string& n : enum_names<SolverMethod>())
    EXPECT_EQ(enum_name(enum_from_name<SolverMethod>(n)), n);
  for (const std::string& n : enum_names<TerrainType>())
    EXPECT_EQ(enum_name(enum_from_name<TerrainType>(n)), n);
}

TEST(EnumNames, ADeprecatedAliasReadsAsTheNewValueAndIsNeverWritten) {
  EXPECT_EQ(enum_from_name<SolverMethod>("mpi"), SolverMethod::kModifiedPolicyIteration);
  EXPECT_EQ(enum_name(SolverMethod::kModifiedPolicyIteration), "modified_pi");
  EXPECT_EQ(enum_deprecation<SolverMethod>("mpi"), "'mpi' is deprecated: use 'modified_pi'");
  EXPECT_EQ(enum_deprecation<SolverMethod>("modified_pi"), "");
  EXPECT_EQ(enum_deprecation<TerrainFamily>("flat"), "");  // no aliases
  EXPECT_EQ(enum_names_joined<SolverMethod>(), "jacobi, gauss_seidel, modified_pi, petsc");
  EXPECT_THROW(enum_from_name<SolverMethod>("MPI"), std::invalid_argument);
}

TEST(TerrainTypes, ArePresetCsvEveryFamilyInOrderThenStochastic) {
  const auto names = enum_names<TerrainType>();
  const auto families = terrain_family_names();
  ASSERT_EQ(names.size(), families.size() + 3);
  EXPECT_EQ(names.front(), "preset");
  EXPECT_EQ(names[1], "csv");
  EXPECT_EQ(names.back(), "stochastic");
  for (std::size_t i = 0; i < families.size(); ++i) {
    EXPECT_EQ(names[2 + i], families[i]);
    const TerrainType t = enum_from_name<TerrainType>(families[i]);
    ASSERT_TRUE(is_family(t));
    EXPECT_EQ(to_string(family_of(t)), families[i]);
  }
  EXPECT_FALSE(is_family(TerrainType::kPreset));
  EXPECT_FALSE(is_family(TerrainType::kCsv));
  EXPECT_FALSE(is_family(TerrainType::kStochastic));
}

TEST(ConfigWarnings, ADeprecatedNameIsAcceptedWithItsFileAndLine) {
  const Config c = Config::parse("[solver]\n\nmethod = mpi\n", "job.ini");
  EXPECT_EQ(c.solver.method, SolverMethod::kModifiedPolicyIteration);
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_EQ(c.warnings[0], "job.ini:3: [solver] method: 'mpi' is deprecated: use 'modified_pi'");
  EXPECT_NE(c.to_ini().find("\nmethod = modified_pi"), std::string::npos);
  EXPECT_TRUE(Config::parse("[solver]\nmethod = modified_pi\n", "job.ini").warnings.empty());
}

TEST(ConfigLines, ALineLongerThanTheReaderTakesIsRefusedByItsNumber) {
  // inih reads at most 198 characters of a line (INI_MAX_LINE 200, with its newline and NUL).
  const std::string comment(190, 'x');
  EXPECT_NO_THROW(Config::parse("[solver]\ngamma = 0.9 ; " + comment.substr(0, 180) + "\n", "job.ini"));
  try {
    Config::parse("[solver]\ngamma = 0.9 ; " + comment + "\n", "job.ini");
    FAIL() << "a 204-character line was read";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("job.ini:2: line longer than"), std::string::npos) << e.what();
  }
  // Every line cg_solve --defaults writes can be read back.
  std::istringstream defaults(Config::parse("", "<defaults>").to_ini());
  for (std::string line; std::getline(defaults, line);) EXPECT_LE(line.size(), 198u) << line;
}

}  // namespace
}  // namespace cgopt
