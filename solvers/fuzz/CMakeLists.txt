# The SDPA reader's mutation test (tests/solvers/sdpa_fuzz_test.cpp) built once more with
# AddressSanitizer + UBSan, compiled directly from the reader sources so that nothing else needs
# to be instrumented. Registered with ctest as `sdpa_fuzz_asan` (label "solvers"); bounded to a
# fixed number of mutations (about 10-20 s). Skipped when the whole build is already sanitized
# (GYROSYN_SANITIZE) or the compiler cannot link sanitized code.
if(NOT GYROSYN_BUILD_TESTS OR GYROSYN_SANITIZE)
  return()
endif()

include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS "-fsanitize=address,undefined")
set(CMAKE_REQUIRED_LINK_OPTIONS "-fsanitize=address,undefined")
check_cxx_source_compiles("int main() { return 0; }" GYROSYN_HAVE_ASAN_UBSAN)
unset(CMAKE_REQUIRED_FLAGS)
unset(CMAKE_REQUIRED_LINK_OPTIONS)
if(NOT GYROSYN_HAVE_ASAN_UBSAN)
  message(STATUS "sdpa_fuzz_asan: the compiler cannot build with -fsanitize=address,undefined; skipped")
  return()
endif()

add_executable(sdpa_fuzz_asan_test
  ${PROJECT_SOURCE_DIR}/tests/solvers/sdpa_fuzz_test.cpp
  ${PROJECT_SOURCE_DIR}/solvers/src/sdpa_format.cpp
  ${PROJECT_SOURCE_DIR}/solvers/src/sdp_problem.cpp)
target_include_directories(sdpa_fuzz_asan_test PRIVATE ${PROJECT_SOURCE_DIR}/solvers/include)
target_link_libraries(sdpa_fuzz_asan_test PRIVATE Eigen3::Eigen GTest::gtest_main Threads::Threads)
target_compile_options(sdpa_fuzz_asan_test PRIVATE
  -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -O1 -g)
target_link_options(sdpa_fuzz_asan_test PRIVATE -fsanitize=address,undefined)
target_compile_definitions(sdpa_fuzz_asan_test PRIVATE
  GYROSYN_SDPLIB_DIR="${GYROSYN_SDPLIB_DIR}"
  GYROSYN_FUZZ_ITERATIONS=3000)
add_test(NAME sdpa_fuzz_asan COMMAND sdpa_fuzz_asan_test)
set_tests_properties(sdpa_fuzz_asan PROPERTIES
  LABELS solvers
  TIMEOUT 120
  ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:allocator_may_return_null=0;UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1")
