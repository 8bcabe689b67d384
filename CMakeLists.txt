cmake_minimum_required(VERSION 3.22)
project(gyrosyn VERSION 0.1.0 LANGUAGES C CXX Fortran)

# gyrosyn: gain-scheduled LQ synthesis for flexible AMB rotors.
# Modules (the folders are the architecture):
#   model/      rotors, FE assembly, plane reduction, LPV plants (no SDPs)
#   solvers/    SDP problems and solvers (no rotors)
#   synthesis/  LPV plant -> SDP -> gain tables; hosts the CLI `gyrosyn`

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GYROSYN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GYROSYN_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(GYROSYN_SANITIZE "Build with AddressSanitizer and UBSan" OFF)

if(GYROSYN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wall> $<$<COMPILE_LANGUAGE:CXX>:-Wextra>)

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
find_package(LAPACK REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
# gyrosyn serve: Debian's cpp-httplib 0.11 is a header plus libcpp-httplib (keep its -D flags).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig REQUIRED)
add_library(gyrosyn_cholmod INTERFACE)
target_include_directories(gyrosyn_cholmod SYSTEM INTERFACE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(gyrosyn_cholmod INTERFACE ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY})

find_library(SLICOT_LIBRARY slicot REQUIRED)
add_library(gyrosyn_slicot INTERFACE)
target_link_libraries(gyrosyn_slicot INTERFACE ${SLICOT_LIBRARY} LAPACK::LAPACK gfortran)

find_path(SPECTRA_INCLUDE_DIR Spectra/SymEigsSolver.h REQUIRED)

add_subdirectory(model)
add_subdirectory(solvers)
add_subdirectory(synthesis)

if(GYROSYN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
  if(TARGET serve_test)
    target_link_libraries(serve_test PRIVATE PkgConfig::HTTPLIB)
  endif()
endif()
if(GYROSYN_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
  if(TARGET serve_load_bench)
    target_link_libraries(serve_load_bench PRIVATE PkgConfig::HTTPLIB Threads::Threads)
  endif()
endif()
# ASan/UBSan build of the SDPA reader mutation test (ctest: sdpa_fuzz_asan).
add_subdirectory(solvers/fuzz)
