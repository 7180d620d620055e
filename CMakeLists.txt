cmake_minimum_required(VERSION 3.25)
project(jumpsim VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(JUMPSIM_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(JUMPSIM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(JUMPSIM_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(JUMPSIM_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; scripts/fuzz.sh)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(JUMPSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(JUMPSIM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "JUMPSIM_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only: Boost.Odeint
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)

# The commit, baked into results so that every output says what produced it: a header
# regenerated at every build (cmake/commit_header.cmake), not a value frozen at configure time.
set(JUMPSIM_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
add_custom_target(jumpsim_commit ALL
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${JUMPSIM_GENERATED_DIR}/jumpsim_commit.hpp
          -P ${CMAKE_SOURCE_DIR}/cmake/commit_header.cmake
  BYPRODUCTS ${JUMPSIM_GENERATED_DIR}/jumpsim_commit.hpp
  COMMENT "Recording the git commit"
  VERBATIM)

add_subdirectory(core)
# Libraries of later issues plug in here, in dependency order: core <- sweep <- optim <- cli.
foreach(lib sweep optim)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${lib}/CMakeLists.txt)
    add_subdirectory(${lib})
  endif()
endforeach()
add_subdirectory(cli)

if(JUMPSIM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(JUMPSIM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(JUMPSIM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
