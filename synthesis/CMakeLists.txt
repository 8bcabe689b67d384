# gyrosyn_synthesis: LPV plant -> SDP -> gain tables; output files. The CLI lives in cli/.
file(GLOB GYROSYN_SYNTHESIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(gyrosyn_synthesis STATIC ${GYROSYN_SYNTHESIS_SOURCES})
target_include_directories(gyrosyn_synthesis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                              PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(gyrosyn_synthesis PUBLIC gyrosyn_model gyrosyn_solvers nlohmann_json::nlohmann_json
                                        PRIVATE PkgConfig::MATIO PkgConfig::NLOPT gyrosyn_slicot
                                                tomlplusplus::tomlplusplus Threads::Threads)

# One executable; each subcommand registers itself from its own cli/command_*.cpp file.
file(GLOB GYROSYN_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(gyrosyn ${GYROSYN_CLI_SOURCES})
target_include_directories(gyrosyn PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_link_libraries(gyrosyn PRIVATE gyrosyn_synthesis CLI11::CLI11 nlohmann_json::nlohmann_json
                                      tomlplusplus::tomlplusplus)
set_target_properties(gyrosyn PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# gyrosyn serve (cli/command_serve.cpp): HTTP server and its threads.
target_link_libraries(gyrosyn PRIVATE PkgConfig::HTTPLIB Threads::Threads)
