# One test executable per *_test.cpp file, so one broken test file never blocks the rest.
include(GoogleTest)
set(GYROSYN_SOURCE_DIR ${PROJECT_SOURCE_DIR})
set(GYROSYN_SDPLIB_DIR ${PROJECT_SOURCE_DIR}/tests/data/sdplib)  # SDPLIB problems kept in the repository

# Each module's tests link only that module's libraries (the layering holds in the tests too);
# the CLI tests run the built executable.
set(GYROSYN_TEST_LIBS_model gyrosyn::model nlohmann_json::nlohmann_json PkgConfig::MATIO)
set(GYROSYN_TEST_LIBS_solvers gyrosyn::solvers gyrosyn::formats)
set(GYROSYN_TEST_LIBS_synthesis gyrosyn::service gyrosyn::tuning gyrosyn::sweep gyrosyn::cluster
                                gyrosyn::jobs)
# Tests whose concurrency would expose a multi-threaded OpenBLAS called from several threads.
set(GYROSYN_TESTS_WITH_DEFAULT_BLAS_THREADS job_service_test sweep_cli_test)
foreach(module model solvers synthesis)
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
  foreach(src ${tests})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE ${GYROSYN_TEST_LIBS_${module}} GTest::gtest_main GTest::gmock
                                          Threads::Threads)
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE
      GYROSYN_SOURCE_DIR="${GYROSYN_SOURCE_DIR}"
      GYROSYN_SDPLIB_DIR="${GYROSYN_SDPLIB_DIR}"
      GYROSYN_EXECUTABLE="$<TARGET_FILE:gyrosyn>")
    add_dependencies(${name} gyrosyn)
    set(extra_properties "")
    if(name IN_LIST GYROSYN_TESTS_WITH_DEFAULT_BLAS_THREADS)
      # As a user runs it: OpenBLAS's own default thread count, which gyrosyn must limit itself.
      set(extra_properties ENVIRONMENT_MODIFICATION "OPENBLAS_NUM_THREADS=unset:")
    endif()
    if(name STREQUAL "slurm_test")
      # One private Slurm at a time: two test processes starting daemons at once raced (a held
      # array task ran before the test cancelled it).
      list(APPEND extra_properties RESOURCE_LOCK private_slurm)
    endif()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${module} ${extra_properties})
  endforeach()
endforeach()
# The service tests speak HTTP to `gyrosyn serve` with cpp-httplib's client.
foreach(http_test serve_test hostile_service_test web_page_test)
  if(TARGET ${http_test})
    target_link_libraries(${http_test} PRIVATE PkgConfig::HTTPLIB)
  endif()
endforeach()
# The results page in a browser keeps its screenshots and DOM dumps here.
if(TARGET web_page_test)
  target_compile_definitions(web_page_test PRIVATE
    GYROSYN_TEST_ARTEFACTS_DIR="${PROJECT_BINARY_DIR}/test-artefacts")
endif()
# Install into a temporary prefix and build a consumer project against the package.
add_test(NAME install_and_consume
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(install_and_consume PROPERTIES LABELS install TIMEOUT 600 RUN_SERIAL TRUE)
