# gyrosyn::solvers — SDP problems, SDPA I/O and solver backends. Knows nothing of rotors.
file(GLOB GYROSYN_SOLVERS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
gyrosyn_add_library(solvers solvers ${GYROSYN_SOLVERS_SOURCES})
target_link_libraries(gyrosyn_solvers PUBLIC Eigen3::Eigen
                                      PRIVATE PkgConfig::IPOPT gyrosyn_cholmod Threads::Threads)
