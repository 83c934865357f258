cmake_minimum_required(VERSION 3.25)

# Version: scikit-build-core passes SKBUILD_PROJECT_VERSION; a plain CMake build reads pyproject.toml.
if(DEFINED SKBUILD_PROJECT_VERSION)
  set(CGOPT_VERSION ${SKBUILD_PROJECT_VERSION})
else()
  file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/pyproject.toml" _version_line REGEX "^version = ")
  string(REGEX REPLACE "^version = \"([^\"]+)\"" "\\1" CGOPT_VERSION "${_version_line}")
endif()

project(cgopt VERSION ${CGOPT_VERSION} LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Tests and benchmarks: on in a plain CMake build (a developer's), off by default in `pip install .`
# (scikit-build-core sets SKBUILD), which then needs no GoogleTest; scripts/test.sh turns them on
# (scripts/setup.sh --tests). Once set, the build folder's cache keeps the choice.
if(SKBUILD)
  set(_cgopt_developer_default OFF)
else()
  set(_cgopt_developer_default ON)
endif()
option(CGOPT_BUILD_TESTS "Build the C++ tests (GoogleTest, run by CTest)" ${_cgopt_developer_default})
option(CGOPT_BUILD_PYTHON "Build the pybind11 module cgopt._core" ON)
option(CGOPT_BUILD_BENCH "Build the benchmarks in bench/" ${_cgopt_developer_default})
option(CGOPT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CGOPT_FUZZ "Build the libFuzzer target tests/fuzz (clang; implies the sanitizers)" OFF)
option(CGOPT_NATIVE "Tune for the building machine's CPU (-march=native): fused multiply-adds make a \
step ~25 % faster. Turn off for a binary that must run on other x86-64 machines." ON)
option(CGOPT_MPI "cg_solve under mpirun: the transition build split over MPI ranks (docs/mpi.md); \
needs MPI, off (with a message) where it is not found" ON)
option(CGOPT_PETSC "[solver] method = petsc: the MDP solved on PETSc over cg_solve's MPI ranks \
(docs/mpi.md); needs PETSc and CGOPT_MPI, off (with a message) where PETSc is not found" ON)
option(CGOPT_LTO "Link-time optimisation (inlines the right-hand side into the integrators)" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 CONFIG REQUIRED COMPONENTS cvode nvecserial sunnonlinsolfixedpoint)
find_package(Boost 1.74 CONFIG REQUIRED)  # header-only: Boost.Odeint
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(CLI11 2.0 CONFIG REQUIRED)  # cg_solve's command line
find_package(nlohmann_json 3.10 CONFIG REQUIRED)  # summary.json
find_package(PkgConfig REQUIRED)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)  # INI parsing (Config)

if(CGOPT_SANITIZE OR CGOPT_FUZZ)
  # float-cast-overflow: GCC's "undefined" leaves it out (clang's includes it).
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
endif()
if(CGOPT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CGOPT_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for libFuzzer in the whole core
endif()

# No fused multiply-adds by default (GCC contracts wherever the target has FMA, e.g. on aarch64 or
# with -march=native): the terrain must satisfy exact identities, such as a knot's height being the
# same from both sides, and a sum of the knots' rescaled features staying exactly zero.
add_compile_options(-ffp-contract=off)
set(CGOPT_FUSED_MULTIPLY_ADDS OFF)
if(CGOPT_NATIVE AND NOT (CGOPT_SANITIZE OR CGOPT_FUZZ))
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native CGOPT_HAS_MARCH_NATIVE)
  if(CGOPT_HAS_MARCH_NATIVE)
    add_compile_options(-march=native)
    set(CGOPT_FUSED_MULTIPLY_ADDS ON)  # in the swing kernel (below)
  else()
    message(STATUS "cgopt: the compiler does not take -march=native; building for its default CPU")
  endif()
endif()
if(CGOPT_LTO AND NOT (CGOPT_SANITIZE OR CGOPT_FUZZ))
  include(CheckIPOSupported)
  check_ipo_supported(RESULT CGOPT_HAS_IPO OUTPUT _ipo_output LANGUAGES CXX)
  if(CGOPT_HAS_IPO)
    set(CMAKE_INTERPROCEDURAL_OPTIMIZATION ON)
  else()
    message(STATUS "cgopt: link-time optimisation unavailable: ${_ipo_output}")
  endif()
endif()

# The version header is generated into its own include root, under the core layer's folder.
configure_file(cpp/include/cgopt/core/version.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/cgopt/core/version.hpp @ONLY)

# Third-party libraries every layer may use.
add_library(cgopt_deps INTERFACE)
target_link_libraries(cgopt_deps INTERFACE
  Eigen3::Eigen Boost::headers OpenMP::OpenMP_CXX PkgConfig::INIH nlohmann_json::nlohmann_json
  SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunnonlinsolfixedpoint)

# The numerical core as layers (docs/architecture.md): cpp/include/cgopt/<layer>/ holds a layer's
# public headers and cpp/src/<layer>/ its sources and private headers. Each layer is one object
# library that links only the layers below it, and sees only their headers: its include root is a
# folder of the build tree holding cgopt/<layer> alone (a symbolic link to the layer's header
# folder), so `#include "cgopt/<higher layer>/..."` or another layer's private header does not
# compile (tests/cmake/layer_probes.cmake shows it). Sources are listed by name: a new source goes
# into its layer's list and takes that layer's flags.
set(CGOPT_LAYERS)
function(cgopt_layer layer)
  cmake_parse_arguments(L "" "" "SOURCES;USES" ${ARGN})
  set(root ${CMAKE_CURRENT_BINARY_DIR}/layer_include/${layer})
  file(MAKE_DIRECTORY ${root}/cgopt)
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include/cgopt/${layer} ${root}/cgopt/${layer} SYMBOLIC)
  list(TRANSFORM L_SOURCES PREPEND cpp/src/${layer}/)
  add_library(cgopt_${layer} OBJECT ${L_SOURCES})
  target_include_directories(cgopt_${layer} PUBLIC ${root}
                             PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/${layer})
  list(TRANSFORM L_USES PREPEND cgopt_)
  target_link_libraries(cgopt_${layer} PUBLIC cgopt_deps ${L_USES})
  target_compile_options(cgopt_${layer} PRIVATE -Wall -Wextra -Wpedantic)
  # Linked statically everywhere: hidden symbols let the compiler inline and call directly inside
  # the Python module too (default visibility in a shared object routes every call through the PLT).
  set_target_properties(cgopt_${layer} PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  set(CGOPT_LAYERS ${CGOPT_LAYERS} cgopt_${layer} PARENT_SCOPE)
endfunction()

# core: units, enum name tables, parameter descriptions and their JSON, messages, UTF-8 checks,
# the system services every layer uses (files written atomically, locks, the memory budget),
# run-folder files (.npy), the version
cgopt_layer(core SOURCES parameter_fields.cpp file_writes.cpp file_lock.cpp memory_budget.cpp run_files.cpp)
target_include_directories(cgopt_core PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
# terrain: profiles, generators and presets, statistics, CSV, stochastic step grounds. Kept out of
# link-time inlining: a function inlined by LTO takes its caller's floating-point contraction, so a
# height inlined into the swing's loop would differ in the last bit from the same height computed
# anywhere else.
cgopt_layer(terrain USES core SOURCES terrain.cpp terrain_families.cpp terrain_presets.cpp
            terrain_stats.cpp terrain_csv.cpp stochastic_terrain.cpp)
set_target_properties(cgopt_terrain PROPERTIES INTERPROCEDURAL_OPTIMIZATION OFF)
# model: the walker interface; the compass gait's parameters, actions, coordinates, equations of
# motion (mass matrix, bias, kinematics), the swing phase as an ODE with its events, impacts and
# toe-off; the rimless wheel (on slopes, and on a deterministic terrain)
cgopt_layer(model USES terrain core SOURCES model_params.cpp action_set.cpp walker_state.cpp
            compass_gait.cpp swing_system.cpp impact.cpp toe_off.cpp rimless_wheel.cpp rimless_wheel_on_terrain.cpp)
# simulation: the integrators behind one interface (Boost.Odeint, CVODE), event location, one
# step, its energy ledger
cgopt_layer(simulation USES model terrain core SOURCES swing_integrator.cpp odeint_integrator.cpp
            cvode_integrator.cpp step_simulator.cpp energy_ledger.cpp compass_gait_walker.cpp)
# mdp: mesh (uniform, and variable-resolution with the rows' landings), transitions (rows, chunked build, checkpoint, file), value iteration; stochastic/:
# the stochastic-terrain transitions, their merged MDP and its first-passage analysis
cgopt_layer(mdp USES simulation model terrain core SOURCES mesh.cpp variable_mesh.cpp landings.cpp transitions.cpp
            build_checkpoint.cpp walker_rows.cpp chunked_build.cpp transition_builder.cpp
            value_iteration.cpp policy_ledger.cpp unreachable_nodes.cpp row_sharing.cpp mdp_refinement.cpp refinement_checkpoint.cpp
            stochastic/stochastic_transitions.cpp stochastic/stochastic_mdp.cpp
            stochastic/first_passage.cpp stochastic/walker_chain.cpp stochastic/chain_refinement.cpp)
# control: high-level controllers, trials, their metrics, Monte Carlo walks on stochastic terrain;
# a walker's policy lookup, walks and trials
cgopt_layer(control USES mdp simulation model terrain core SOURCES controllers.cpp trial.cpp
            trial_metrics.cpp stochastic_walks.cpp walker_policy.cpp walker_walks.cpp walker_trial.cpp)
# parallel: the processes of a run (one, or MPI ranks: cgopt_parallel_mpi below) and the MDP in
# PETSc's format (the PETSc solver: cgopt_parallel_petsc below)
cgopt_layer(parallel USES mdp simulation model terrain core SOURCES process_group.cpp rank_row_sharing.cpp
            petsc_export.cpp)
# job: the configuration and cg_solve's pipeline (a file per stage), the scan, progress
cgopt_layer(job USES control parallel mdp simulation model terrain core SOURCES config.cpp
            controller_factory.cpp pipeline.cpp pipeline_transitions.cpp pipeline_solve.cpp pipeline_predict.cpp
            pipeline_simulate.cpp pipeline_stochastic.cpp pipeline_refined_mdp.cpp pipeline_tree_files.cpp pipeline_walker_terrain.cpp run_outputs.cpp transitions_cache.cpp scan.cpp scale_bisection.cpp
            progress_reporter.cpp)

# The swing kernel, where fused multiply-adds pay (with CGOPT_NATIVE): the swing's right-hand side
# (mass matrix, accelerations, kinematics), its events and the Dormand-Prince stepping. Everything
# else keeps -ffp-contract=off.
if(CGOPT_FUSED_MULTIPLY_ADDS)
  set_source_files_properties(cpp/src/model/compass_gait.cpp cpp/src/model/swing_system.cpp
                              cpp/src/simulation/odeint_integrator.cpp
                              PROPERTIES COMPILE_OPTIONS -ffp-contract=fast)
endif()

# The umbrella library: every layer's objects, for the module, cg_solve, tests and benchmarks,
# which see every public header (cpp/include).
set(_cgopt_objects)
foreach(layer IN LISTS CGOPT_LAYERS)
  list(APPEND _cgopt_objects $<TARGET_OBJECTS:${layer}>)
endforeach()
add_library(cgopt STATIC ${_cgopt_objects})
target_include_directories(cgopt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include
                           ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(cgopt PUBLIC cgopt_deps)

add_executable(cg_solve apps/cg_solve.cpp)
target_link_libraries(cg_solve PRIVATE cgopt CLI11::CLI11)

# MPI and PETSc: only cg_solve links them (the module and the core do not), through two more
# parallel-layer targets: cgopt_parallel_mpi (the MPI process group) and cgopt_parallel_petsc (the
# PETSc solver).
function(cgopt_parallel_part name source)
  add_library(${name} OBJECT cpp/src/parallel/${source})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/parallel)
  target_link_libraries(${name} PUBLIC cgopt_parallel ${ARGN})
  target_compile_options(${name} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()
if(CGOPT_MPI)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    cgopt_parallel_part(cgopt_parallel_mpi mpi_process_group.cpp MPI::MPI_CXX)
    target_link_libraries(cg_solve PRIVATE cgopt_parallel_mpi)
    target_compile_definitions(cg_solve PRIVATE CGOPT_WITH_MPI=1)
    if(CGOPT_PETSC)
      pkg_check_modules(PETSC IMPORTED_TARGET petsc)
      if(PETSC_FOUND)
        cgopt_parallel_part(cgopt_parallel_petsc petsc_solver.cpp MPI::MPI_CXX PkgConfig::PETSC)
        target_link_libraries(cg_solve PRIVATE cgopt_parallel_petsc)
        target_compile_definitions(cg_solve PRIVATE CGOPT_WITH_PETSC=1)
      else()
        message(STATUS "cgopt: PETSc not found; [solver] method = petsc is refused (needs libpetsc-real-dev)")
        set(CGOPT_PETSC OFF)
      endif()
    endif()
  else()
    message(STATUS "cgopt: MPI not found; cg_solve runs one process (CGOPT_MPI needs libopenmpi-dev)")
    set(CGOPT_MPI OFF)
  endif()
endif()
if(NOT CGOPT_MPI)
  set(CGOPT_PETSC OFF)  # PETSc runs over cg_solve's MPI ranks
endif()

if(CGOPT_BUILD_PYTHON)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
  file(GLOB CGOPT_BINDING_SOURCES CONFIGURE_DEPENDS bindings/*.cpp)
  pybind11_add_module(_core ${CGOPT_BINDING_SOURCES})
  target_link_libraries(_core PRIVATE cgopt)
  install(TARGETS _core DESTINATION cgopt)
endif()

if(DEFINED SKBUILD_SCRIPTS_DIR)
  install(TARGETS cg_solve RUNTIME DESTINATION ${SKBUILD_SCRIPTS_DIR})
else()
  install(TARGETS cg_solve RUNTIME DESTINATION bin)
endif()

if(CGOPT_BUILD_BENCH)
  add_executable(bench_step bench/bench_step.cpp)
  target_link_libraries(bench_step PRIVATE cgopt CLI11::CLI11)
  add_executable(bench_sweep bench/bench_sweep.cpp)
  target_link_libraries(bench_sweep PRIVATE cgopt CLI11::CLI11)
endif()

if(CGOPT_FUZZ)
  add_executable(fuzz_inputs tests/fuzz/fuzz_inputs.cpp)
  target_link_libraries(fuzz_inputs PRIVATE cgopt)
  target_link_options(fuzz_inputs PRIVATE -fsanitize=fuzzer)
endif()

if(CGOPT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB_RECURSE CGOPT_TEST_SOURCES CONFIGURE_DEPENDS tests/cpp/*.cpp)
  add_executable(cgopt_tests ${CGOPT_TEST_SOURCES})
  target_link_libraries(cgopt_tests PRIVATE cgopt GTest::gtest GTest::gtest_main)
  # Shared helpers (tests/cpp/test_helpers.hpp); the model layer's private fast_sincos.hpp.
  target_include_directories(cgopt_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests/cpp
                             ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/model ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/simulation)
  if(CGOPT_FUSED_MULTIPLY_ADDS)
    # fast_sincos' test is compiled as its callers in the swing kernel are.
    set_source_files_properties(tests/cpp/model/test_fast_sincos.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=fast)
  endif()
  if(TARGET cgopt_parallel_petsc)  # the PETSc solver's test (one process)
    target_link_libraries(cgopt_tests PRIVATE cgopt_parallel_petsc)
    target_compile_definitions(cgopt_tests PRIVATE CGOPT_WITH_PETSC=1)
  endif()
  include(GoogleTest)
  gtest_discover_tests(cgopt_tests DISCOVERY_TIMEOUT 60)
  include(tests/cmake/layer_probes.cmake)
endif()
