cmake_minimum_required(VERSION 3.25)
project(greenmps VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(GREENMPS_WERROR "Treat warnings as errors" ON)
option(GREENMPS_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(GREENMPS_NATIVE "Optimise for the building machine's CPU (-march=native)" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenMP REQUIRED)
find_package(GTest REQUIRED)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
# GCC 12 reports false -Wrestrict/-Wmaybe-uninitialized inside libstdc++ string code at -O3
# (GCC bugs 105329, 105562); they are not about our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-restrict -Wno-maybe-uninitialized)
endif()
if(GREENMPS_WERROR)
  add_compile_options(-Werror)
endif()
if(GREENMPS_NATIVE AND NOT GREENMPS_SANITIZE)
  add_compile_options(-march=native)
endif()
if(GREENMPS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Version and git commit, baked in for provenance.json: regenerated on every build (not only
# at configure time), so a build after a commit names that commit.
add_custom_target(greenmps_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
          -DIN=${CMAKE_SOURCE_DIR}/src/version.hpp.in -DOUT=${CMAKE_BINARY_DIR}/generated/version.hpp
          -DPROJECT_VERSION=${PROJECT_VERSION} -DCMAKE_CXX_COMPILER_ID=${CMAKE_CXX_COMPILER_ID}
          -DCMAKE_CXX_COMPILER_VERSION=${CMAKE_CXX_COMPILER_VERSION}
          -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE} -P ${CMAKE_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/version.hpp
  COMMENT "greenmps version and git commit" VERBATIM)

# The one core library: the app, every test and every benchmark link it.
add_library(greenmps_core
  src/mps/kernel.cpp
  src/mps/neighbors.cpp
  src/mps/ppe.cpp
  src/mps/solver.cpp
  src/mps/two_level.cpp
  src/case/case_checks.cpp
  src/case/case_loader.cpp
  src/case/case_writer.cpp
  src/case/geometry.cpp
  src/case/green_water.cpp
  src/case/overrides.cpp
  src/case/toml_reader.cpp
  src/run/atomic_file.cpp
  src/run/bench.cpp
  src/run/checkpoint.cpp
  src/run/diagnose.cpp
  src/run/estimate.cpp
  src/run/folder_lock.cpp
  src/run/probes.cpp
  src/run/provenance.cpp
  src/run/resume.cpp
  src/run/run.cpp
  src/run/run_guards.cpp
  src/run/series.cpp
  src/run/vtu.cpp
  src/study/report.cpp
  src/study/study.cpp
  src/study/study_run.cpp
  src/study/study_slurm.cpp
)
target_include_directories(greenmps_core PUBLIC src ${CMAKE_BINARY_DIR}/generated)
add_dependencies(greenmps_core greenmps_version)
target_link_libraries(greenmps_core PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
# Eigen is a system header: keep its warnings out of -Werror.
get_target_property(_eigen_inc Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(greenmps_core SYSTEM PUBLIC ${_eigen_inc})

add_executable(greenmps apps/main.cpp)
target_link_libraries(greenmps PRIVATE greenmps_core CLI11::CLI11)

enable_testing()
add_subdirectory(tests)
