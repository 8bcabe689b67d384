# gyrosyn::tuning — NLopt tuning of the synthesis weights.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
gyrosyn_add_library(tuning tuning ${sources})
target_link_libraries(gyrosyn_tuning PUBLIC gyrosyn::jobs gyrosyn::simulation
                                     PRIVATE PkgConfig::NLOPT Threads::Threads)
