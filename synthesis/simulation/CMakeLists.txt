# gyrosyn::simulation — run-up of the full model under the observer-based controllers, and the
# frozen-speed unbalance response.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
gyrosyn_add_library(simulation simulation ${sources})
target_link_libraries(gyrosyn_simulation PUBLIC gyrosyn::synthesis)
