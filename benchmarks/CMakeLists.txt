# Benchmarks print tables; they are never run by ctest.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE gyrosyn::jobs)
  target_compile_definitions(${name} PRIVATE
    GYROSYN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GYROSYN_SDPLIB_DIR="${PROJECT_SOURCE_DIR}/tests/data/sdplib")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/benchmarks)
endforeach()
if(TARGET serve_load_bench)
  target_link_libraries(serve_load_bench PRIVATE PkgConfig::HTTPLIB Threads::Threads)
endif()
