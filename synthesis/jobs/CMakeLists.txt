# gyrosyn::jobs — job files (TOML/JSON, one key table) and the synthesis job.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
gyrosyn_add_library(jobs jobs ${sources})
target_link_libraries(gyrosyn_jobs PUBLIC gyrosyn::synthesis gyrosyn::simulation gyrosyn::formats
                                          nlohmann_json::nlohmann_json
                                   PRIVATE tomlplusplus::tomlplusplus)
