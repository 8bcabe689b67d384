# gyrosyn::model — rotors, FE assembly, plane reduction, LPV plants. Knows nothing of SDPs.
file(GLOB GYROSYN_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

# The default rotors are compiled in from the shipped TOML files.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/rotors/mbc500.toml GYROSYN_MBC500_TOML)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/rotors/mbc500_heavy.toml GYROSYN_MBC500_HEAVY_TOML)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/default_rotor.cpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/default_rotor.cpp @ONLY)

gyrosyn_add_library(model model ${GYROSYN_MODEL_SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/default_rotor.cpp)
target_include_directories(gyrosyn_model SYSTEM PRIVATE ${SPECTRA_INCLUDE_DIR})
target_link_libraries(gyrosyn_model PUBLIC Eigen3::Eigen ${CMAKE_DL_LIBS}
                                    PRIVATE tomlplusplus::tomlplusplus gyrosyn_slicot gyrosyn_cholmod)
