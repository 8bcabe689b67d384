cmake_minimum_required(VERSION 3.22)
project(gyrosyn VERSION 0.2.0 LANGUAGES C CXX Fortran)

# gyrosyn: gain-scheduled LQ synthesis for flexible AMB rotors. The folders are the architecture
# (docs/architecture.md); each library depends only on what it needs:
#   model/                 gyrosyn::model       rotors, FE assembly, plane reduction, LPV plants (no SDPs)
#   solvers/               gyrosyn::solvers     SDP problems, SDPA I/O, SDP solvers (no rotors)
#   synthesis/core/        gyrosyn::synthesis   LPV plant -> LMIs -> gain tables, LQ, verification
#   synthesis/simulation/  gyrosyn::simulation  run-up and frozen-speed unbalance response
#   synthesis/formats/     gyrosyn::formats     result files (JSON, MAT, CSV, C header) and plots
#   synthesis/jobs/        gyrosyn::jobs        job files and the synthesis job
#   synthesis/sweep/       gyrosyn::sweep       reduction-order / grid / structure sweeps
#   synthesis/tuning/      gyrosyn::tuning      NLopt weight tuning
#   synthesis/service/     gyrosyn::service     the job service (and its HTTP layer)
#   synthesis/cluster/     gyrosyn::cluster     Slurm batch scripts and sbatch (nothing of rotors)
#   synthesis/cli/         gyrosyn              the command line

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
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

# The instruction set the C++ code is compiled for. Eigen's kernels (Newton assembly, dense
# factorisations) are chosen at compile time, so a baseline x86-64 build runs them with SSE2
# only: on the r = 6/41 synthesis an x86-64-v3 (AVX2 + FMA) build takes about 0.77 of the time.
#   portable   the distribution's baseline (runs on any x86-64; the default)
#   auto       x86-64-v3 where the compiler and the BUILD machine support it, else portable
#   x86-64-v3  AVX2/FMA processors (Intel Haswell, AMD Excavator/Zen and later)
#   native     everything the build machine has (not for binaries that other machines run)
# The libraries pass the flag on to what links them: Eigen 3.4 aligns its heap blocks to 32
# bytes under AVX and to 16 without, and a matrix allocated by code of one kind and freed by
# the other corrupts the heap. A gyrosyn built with AVX2 that meets a processor without it says
# so and exits with 2.
set(GYROSYN_CPU "portable" CACHE STRING "Instruction set of the build: portable, auto, x86-64-v3, native")
set_property(CACHE GYROSYN_CPU PROPERTY STRINGS portable auto x86-64-v3 native)
set(GYROSYN_CPU_FLAG "")
if(GYROSYN_CPU STREQUAL "auto")
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND NOT CMAKE_CROSSCOMPILING)
    include(CheckCXXCompilerFlag)
    check_cxx_compiler_flag(-march=x86-64-v3 GYROSYN_COMPILER_HAS_X86_64_V3)
    if(GYROSYN_COMPILER_HAS_X86_64_V3)
      try_run(GYROSYN_CPU_PROBE_RUN GYROSYN_CPU_PROBE_COMPILE ${CMAKE_BINARY_DIR}/cpu_probe
              ${CMAKE_CURRENT_SOURCE_DIR}/cmake/cpu_has_x86_64_v3.cpp)
      if(GYROSYN_CPU_PROBE_COMPILE AND GYROSYN_CPU_PROBE_RUN EQUAL 0)
        set(GYROSYN_CPU_FLAG -march=x86-64-v3)
      endif()
    endif()
  endif()
elseif(GYROSYN_CPU STREQUAL "x86-64-v3")
  set(GYROSYN_CPU_FLAG -march=x86-64-v3)
elseif(GYROSYN_CPU STREQUAL "native")
  set(GYROSYN_CPU_FLAG -march=native)
elseif(NOT GYROSYN_CPU STREQUAL "portable")
  message(FATAL_ERROR "GYROSYN_CPU must be auto, portable, x86-64-v3 or native, got '${GYROSYN_CPU}'")
endif()
if(GYROSYN_CPU_FLAG)
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:${GYROSYN_CPU_FLAG}>)
  message(STATUS "gyrosyn: C++ compiled with ${GYROSYN_CPU_FLAG} (GYROSYN_CPU=${GYROSYN_CPU})")
else()
  message(STATUS "gyrosyn: C++ compiled for the baseline x86-64 (GYROSYN_CPU=${GYROSYN_CPU})")
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(GYROSYN_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/gyrosyn)

# --- third-party dependencies (the package config below finds the same ones) ---------------------
# Kept in one list so that the build and the installed package cannot disagree.
set(GYROSYN_FIND_DEPENDENCIES [=[
find_dependency(PkgConfig)
find_dependency(Eigen3 3.3 NO_MODULE)
find_dependency(nlohmann_json 3)
find_dependency(tomlplusplus)
find_dependency(Boost 1.74)
find_dependency(Threads)
find_dependency(LAPACK)
if(NOT TARGET PkgConfig::IPOPT)
  pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
endif()
if(NOT TARGET PkgConfig::NLOPT)
  pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)
endif()
if(NOT TARGET PkgConfig::MATIO)
  pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
endif()
if(NOT TARGET PkgConfig::HTTPLIB)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
endif()
]=])
macro(gyrosyn_find_required)
  find_package(${ARGN} REQUIRED)
endmacro()
string(REPLACE "find_dependency(" "gyrosyn_find_required(" _gyrosyn_find "${GYROSYN_FIND_DEPENDENCIES}")
cmake_language(EVAL CODE "${_gyrosyn_find}")
find_package(CLI11 REQUIRED)  # the command line only; not needed by library users

find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig REQUIRED)
find_library(SLICOT_LIBRARY slicot REQUIRED)
find_path(SPECTRA_INCLUDE_DIR Spectra/SymEigsSolver.h REQUIRED)

# Link interfaces of the libraries without CMake packages (exported with the libraries).
add_library(gyrosyn_cholmod INTERFACE)
target_include_directories(gyrosyn_cholmod SYSTEM INTERFACE $<BUILD_INTERFACE:${CHOLMOD_INCLUDE_DIR}>)
target_link_libraries(gyrosyn_cholmod INTERFACE ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY})
add_library(gyrosyn_slicot INTERFACE)
target_link_libraries(gyrosyn_slicot INTERFACE ${SLICOT_LIBRARY} LAPACK::LAPACK gfortran)
set_target_properties(gyrosyn_cholmod PROPERTIES EXPORT_NAME cholmod_link)
set_target_properties(gyrosyn_slicot PROPERTIES EXPORT_NAME slicot_link)
install(TARGETS gyrosyn_cholmod gyrosyn_slicot EXPORT gyrosynTargets)

# gyrosyn_add_library(NAME EXPORT_NAME SOURCES... ): a static library gyrosyn_NAME with the alias
# gyrosyn::EXPORT_NAME, public headers in <folder>/include (installed), private ones in src/.
function(gyrosyn_add_library name export_name)
  add_library(gyrosyn_${name} STATIC ${ARGN})
  add_library(gyrosyn::${export_name} ALIAS gyrosyn_${name})
  set_target_properties(gyrosyn_${name} PROPERTIES EXPORT_NAME ${export_name})
  # Eigen objects cross the libraries' interfaces (allocated by the caller, resized and freed
  # inside): whatever links a library compiles with its instruction set (see GYROSYN_CPU).
  if(GYROSYN_CPU_FLAG)
    target_compile_options(gyrosyn_${name} PUBLIC $<$<COMPILE_LANGUAGE:CXX>:${GYROSYN_CPU_FLAG}>)
  endif()
  target_include_directories(gyrosyn_${name}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  install(TARGETS gyrosyn_${name} EXPORT gyrosynTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

add_subdirectory(model)
add_subdirectory(solvers)
add_subdirectory(synthesis)

# The layering, checked when CMake configures: what a library must never reach, directly or
# through the libraries it links (LINK_LIBRARIES, private ones included).
function(gyrosyn_links_of target result)
  set(found "")
  set(todo ${target})
  while(todo)
    list(POP_FRONT todo t)
    if(NOT TARGET ${t} OR t IN_LIST found)
      continue()
    endif()
    list(APPEND found ${t})
    get_target_property(type ${t} TYPE)
    if(type STREQUAL "INTERFACE_LIBRARY")
      get_target_property(links ${t} INTERFACE_LINK_LIBRARIES)
    else()
      get_target_property(links ${t} LINK_LIBRARIES)
    endif()
    foreach(l IN LISTS links)
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" l "${l}")
      if(TARGET ${l})
        get_target_property(aliased ${l} ALIASED_TARGET)
        if(aliased)
          set(l ${aliased})
        endif()
        list(APPEND todo ${l})
      endif()
    endforeach()
  endwhile()
  set(${result} ${found} PARENT_SCOPE)
endfunction()
function(gyrosyn_forbid target)
  gyrosyn_links_of(${target} links)
  foreach(forbidden ${ARGN})
    if(forbidden IN_LIST links)
      message(FATAL_ERROR "layering: ${target} must not depend on ${forbidden}")
    endif()
  endforeach()
endfunction()
gyrosyn_forbid(gyrosyn_model gyrosyn_solvers PkgConfig::IPOPT)
gyrosyn_forbid(gyrosyn_solvers gyrosyn_model tomlplusplus::tomlplusplus)
gyrosyn_forbid(gyrosyn_synthesis PkgConfig::NLOPT PkgConfig::MATIO PkgConfig::HTTPLIB
               nlohmann_json::nlohmann_json gyrosyn_formats gyrosyn_jobs)
gyrosyn_forbid(gyrosyn_simulation PkgConfig::NLOPT PkgConfig::MATIO PkgConfig::HTTPLIB
               nlohmann_json::nlohmann_json)
gyrosyn_forbid(gyrosyn_service PkgConfig::HTTPLIB PkgConfig::NLOPT)
gyrosyn_forbid(gyrosyn_cluster gyrosyn_model gyrosyn_solvers gyrosyn_synthesis gyrosyn_jobs)

# --- the installed package: find_package(gyrosyn) -----------------------------------------------
install(EXPORT gyrosynTargets NAMESPACE gyrosyn:: DESTINATION ${GYROSYN_INSTALL_CMAKEDIR})
set(_gyrosyn_config [=[
# gyrosyn %VERSION%: libraries gyrosyn::model, gyrosyn::solvers, gyrosyn::synthesis,
# gyrosyn::simulation, gyrosyn::formats, gyrosyn::jobs, gyrosyn::sweep, gyrosyn::tuning,
# gyrosyn::service, gyrosyn::cluster; the shipped rotor files in GYROSYN_ROTORS_DIR.
@PACKAGE_INIT@
# Before the dependencies: their configs redefine PACKAGE_PREFIX_DIR.
set_and_check(GYROSYN_ROTORS_DIR "@PACKAGE_GYROSYN_ROTORS_INSTALL_DIR@")
include(CMakeFindDependencyMacro)
%FIND_DEPENDENCIES%
include("${CMAKE_CURRENT_LIST_DIR}/gyrosynTargets.cmake")
check_required_components(gyrosyn)
]=])
string(REPLACE "%VERSION%" "${PROJECT_VERSION}" _gyrosyn_config "${_gyrosyn_config}")
string(REPLACE "%FIND_DEPENDENCIES%" "${GYROSYN_FIND_DEPENDENCIES}" _gyrosyn_config
       "${_gyrosyn_config}")
file(WRITE ${PROJECT_BINARY_DIR}/gyrosynConfig.cmake.in "${_gyrosyn_config}")
set(GYROSYN_ROTORS_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/gyrosyn/rotors)
configure_package_config_file(${PROJECT_BINARY_DIR}/gyrosynConfig.cmake.in
  ${PROJECT_BINARY_DIR}/gyrosynConfig.cmake
  INSTALL_DESTINATION ${GYROSYN_INSTALL_CMAKEDIR}
  PATH_VARS GYROSYN_ROTORS_INSTALL_DIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/gyrosynConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/gyrosynConfig.cmake ${PROJECT_BINARY_DIR}/gyrosynConfigVersion.cmake
        DESTINATION ${GYROSYN_INSTALL_CMAKEDIR})
install(DIRECTORY model/rotors/ DESTINATION ${GYROSYN_ROTORS_INSTALL_DIR} FILES_MATCHING PATTERN "*.toml")

if(GYROSYN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(GYROSYN_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
# ASan/UBSan build of the SDPA reader mutation test (ctest: sdpa_fuzz_asan).
add_subdirectory(solvers/fuzz)
