# The `gyrosyn` executable: one file per subcommand (each registers itself), argument parsing and
# printing only; the work is done by the libraries.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(gyrosyn ${sources})
target_include_directories(gyrosyn PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gyrosyn PRIVATE gyrosyn::service_http gyrosyn::service gyrosyn::tuning
                                      gyrosyn::sweep gyrosyn::cluster gyrosyn::jobs CLI11::CLI11
                                      Threads::Threads)
set_target_properties(gyrosyn PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
install(TARGETS gyrosyn RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
