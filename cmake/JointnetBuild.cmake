# Build time (CI builds a clean clone on 2 cores without a compiler cache; bench/RESULTS.md,
# "Build time", has the figures). Both levers act on the test code only: the libraries and
# executables the tests exercise, and bench/, are compiled exactly as before
# (CMAKE_CXX_FLAGS_<CONFIG>: -O3 -DNDEBUG in Release).
#
#   JOINTNET_TEST_OPTIMIZATION  the optimization level of the test code (tests/: the gtest
#                               executables, their support library and test-only tools) in
#                               optimized builds.
#   JOINTNET_PCH                one precompiled header (GoogleTest, Eigen, nlohmann/json and the
#                               standard headers) built once and reused by every gtest executable
#                               (tests/CMakeLists.txt).
#
# Precompiled headers for the shipped libraries were measured and left out: the designer, plant,
# analysis and idl sources spend their time instantiating and optimizing, not parsing, and loading
# a header with Fast DDS, Eigen, JSON and CLI11 made light sources slower (bench/RESULTS.md).
#
# JOINTNET_TEST_OPTIMIZATION is -O1 by default (session 6, bench/RESULTS.md "Build time"): the
# heavy test sources take 0.76-0.77x the CPU of -O3, every test passes, and the unit tests ran in
# 30.7 s against 30.0 s at -O3 (the integration tests spend their time in the -O3 executables).
# An empty value (-DJOINTNET_TEST_OPTIMIZATION=) compiles the tests like the product. JOINTNET_PCH
# stays OFF: with it, GCC 12 reported a false -Warray-bounds in std::string's memcpy
# (tests/designer/designer_io_test.cpp; an error under JOINTNET_WARNINGS_AS_ERRORS), and no whole
# build with it has been measured.
set(JOINTNET_TEST_OPTIMIZATION "-O1" CACHE STRING
    "Optimization flag of the test code in optimized builds (empty: the build type's own)")
option(JOINTNET_PCH "Precompile the tests' common headers once for every gtest executable" OFF)

# The tests' precompiled header: third-party and standard headers only, so editing a jointnet
# header never rebuilds it. A test must still include what it uses: -DJOINTNET_PCH=OFF checks it.
set(JOINTNET_TEST_PCH_HEADERS <gtest/gtest.h> <gmock/gmock.h>
    <algorithm> <array> <atomic> <chrono> <cmath> <cstdint> <cstdio> <cstdlib> <filesystem>
    <fstream> <functional> <iomanip> <iostream> <limits> <map> <memory> <mutex> <optional> <set>
    <sstream> <stdexcept> <string> <string_view> <thread> <utility> <vector>
    <Eigen/Core> <Eigen/Cholesky> <Eigen/Eigenvalues> <Eigen/LU> <nlohmann/json.hpp>)

# jointnet_test_options: linked PRIVATE by test code only (tests/CMakeLists.txt).
add_library(jointnet_test_options INTERFACE)
if(JOINTNET_TEST_OPTIMIZATION)
  # After CMAKE_CXX_FLAGS_<CONFIG> on the command line, so it wins; Debug keeps -O0.
  target_compile_options(jointnet_test_options INTERFACE
    $<$<CONFIG:Release,RelWithDebInfo,MinSizeRel>:${JOINTNET_TEST_OPTIMIZATION}>)
endif()
