# gyrosyn::formats — result files other tools read (JSON, MATLAB v5, CSV, C99 header), atomic
# writes, and the gnuplot plots.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
gyrosyn_add_library(formats formats ${sources})
target_link_libraries(gyrosyn_formats PUBLIC gyrosyn::synthesis gyrosyn::simulation
                                             nlohmann_json::nlohmann_json
                                      PRIVATE PkgConfig::MATIO)
