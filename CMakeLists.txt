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

option(CGOPT_BUILD_TESTS "Build the C++ tests (GoogleTest, run by CTest)" ON)
option(CGOPT_BUILD_PYTHON "Build the pybind11 module cgopt._core" ON)
option(CGOPT_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(CGOPT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CGOPT_FUZZ "Build the libFuzzer target tests/fuzz (clang; implies the sanitizers)" OFF)
option(CGOPT_NATIVE "Tune for the building machine's CPU (-march=native): fused multiply-adds make a \
step ~25 % faster. Turn off for a binary that must run on other x86-64 machines." ON)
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
file(GLOB CGOPT_TERRAIN_SOURCES CONFIGURE_DEPENDS cpp/src/terrain*.cpp)
if(CGOPT_NATIVE AND NOT (CGOPT_SANITIZE OR CGOPT_FUZZ))
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native CGOPT_HAS_MARCH_NATIVE)
  if(CGOPT_HAS_MARCH_NATIVE)
    add_compile_options(-march=native)
    # Fused multiply-adds where they pay: the swing's right-hand side, events and stepping.
    # (fast_sincos' test is compiled as its callers are.)
    set_source_files_properties(cpp/src/compass_gait.cpp cpp/src/swing_system.cpp
                                cpp/src/odeint_integrator.cpp tests/cpp/test_fast_sincos.cpp
                                PROPERTIES COMPILE_OPTIONS -ffp-contract=fast)
  else()
    message(STATUS "cgopt: the compiler does not take -march=native; building for its default CPU")
  endif()
endif()
if(CGOPT_LTO AND NOT (CGOPT_SANITIZE OR CGOPT_FUZZ))
  include(CheckIPOSupported)
  check_ipo_supported(RESULT CGOPT_HAS_IPO OUTPUT _ipo_output LANGUAGES CXX)
  if(CGOPT_HAS_IPO)
    set(CMAKE_INTERPROCEDURAL_OPTIMIZATION ON)
    # The terrain stays out of link-time inlining: a function inlined by LTO takes its caller's
    # floating-point contraction, so a height inlined into the swing's loop would differ in the
    # last bit from the same height computed anywhere else.
    set_source_files_properties(${CGOPT_TERRAIN_SOURCES} PROPERTIES COMPILE_OPTIONS -fno-lto)
  else()
    message(STATUS "cgopt: link-time optimisation unavailable: ${_ipo_output}")
  endif()
endif()

configure_file(cpp/include/cgopt/version.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/cgopt/version.hpp @ONLY)

# The numerical core: one static library linked by the module, cg_solve, tests and benchmarks.
file(GLOB CGOPT_CORE_SOURCES CONFIGURE_DEPENDS cpp/src/*.cpp)
add_library(cgopt_core STATIC ${CGOPT_CORE_SOURCES})
target_include_directories(cgopt_core PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(cgopt_core PUBLIC
  Eigen3::Eigen Boost::headers OpenMP::OpenMP_CXX PkgConfig::INIH nlohmann_json::nlohmann_json
  SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunnonlinsolfixedpoint)
target_compile_options(cgopt_core PRIVATE -Wall -Wextra -Wpedantic)
# Linked statically everywhere: hidden symbols let the compiler inline and call directly inside the
# Python module too (default visibility in a shared object routes every call through the PLT).
set_target_properties(cgopt_core PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

add_executable(cg_solve apps/cg_solve.cpp)
target_link_libraries(cg_solve PRIVATE cgopt_core CLI11::CLI11)

if(CGOPT_BUILD_PYTHON)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
  file(GLOB CGOPT_BINDING_SOURCES CONFIGURE_DEPENDS bindings/*.cpp)
  pybind11_add_module(_core ${CGOPT_BINDING_SOURCES})
  target_link_libraries(_core PRIVATE cgopt_core)
  install(TARGETS _core DESTINATION cgopt)
endif()

if(DEFINED SKBUILD_SCRIPTS_DIR)
  install(TARGETS cg_solve RUNTIME DESTINATION ${SKBUILD_SCRIPTS_DIR})
else()
  install(TARGETS cg_solve RUNTIME DESTINATION bin)
endif()

if(CGOPT_BUILD_BENCH)
  add_executable(bench_step bench/bench_step.cpp)
  target_link_libraries(bench_step PRIVATE cgopt_core CLI11::CLI11)
  add_executable(bench_sweep bench/bench_sweep.cpp)
  target_link_libraries(bench_sweep PRIVATE cgopt_core CLI11::CLI11)
endif()

if(CGOPT_FUZZ)
  add_executable(fuzz_inputs tests/fuzz/fuzz_inputs.cpp)
  target_link_libraries(fuzz_inputs PRIVATE cgopt_core)
  target_link_options(fuzz_inputs PRIVATE -fsanitize=fuzzer)
endif()

if(CGOPT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB CGOPT_TEST_SOURCES CONFIGURE_DEPENDS tests/cpp/*.cpp)
  add_executable(cgopt_tests ${CGOPT_TEST_SOURCES})
  target_link_libraries(cgopt_tests PRIVATE cgopt_core GTest::gtest GTest::gtest_main)
  include(GoogleTest)
  gtest_discover_tests(cgopt_tests DISCOVERY_TIMEOUT 60)
endif()
