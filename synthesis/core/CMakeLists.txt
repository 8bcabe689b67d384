# gyrosyn::synthesis — LPV plant → gain-scheduled LMIs → SDP → gain tables; LQ designs, the
# lower bound, certify refinement, verification. Eigen, model and solvers only.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
gyrosyn_add_library(synthesis synthesis ${sources})
target_link_libraries(gyrosyn_synthesis PUBLIC gyrosyn::model gyrosyn::solvers Eigen3::Eigen)
