# gyrosyn::service — the persistent synthesis job service (queue, workers, restart). No HTTP.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
gyrosyn_add_library(service service ${sources})
target_link_libraries(gyrosyn_service PUBLIC gyrosyn::jobs PRIVATE tomlplusplus::tomlplusplus Threads::Threads)
add_subdirectory(http)
