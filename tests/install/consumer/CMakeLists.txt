# A project that uses an installed gyrosyn (the README's "use it as a library" example).
cmake_minimum_required(VERSION 3.22)
project(gyrosyn_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(gyrosyn REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE gyrosyn::synthesis)
target_compile_definitions(consumer PRIVATE ROTORS_DIR="${GYROSYN_ROTORS_DIR}")
