# gyrosyn::sweep — sweeps over reduction orders × methods × grids × Lyapunov structures.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
gyrosyn_add_library(sweep sweep ${sources})
target_link_libraries(gyrosyn_sweep PUBLIC gyrosyn::jobs PRIVATE Threads::Threads)
