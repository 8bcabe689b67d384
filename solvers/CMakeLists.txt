# gyrosyn_solvers: SDP problems, SDPA I/O and solver backends.
file(GLOB GYROSYN_SOLVERS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(gyrosyn_solvers STATIC ${GYROSYN_SOLVERS_SOURCES})
target_include_directories(gyrosyn_solvers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                            PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(gyrosyn_solvers PUBLIC Eigen3::Eigen
                                      PRIVATE PkgConfig::IPOPT gyrosyn_cholmod Threads::Threads)
