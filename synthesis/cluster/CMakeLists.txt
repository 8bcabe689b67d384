# gyrosyn::cluster — Slurm batch scripts (array jobs and the job that runs after them) and their
# submission with sbatch. Knows shells and sbatch, nothing of rotors, SDPs or job files.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
gyrosyn_add_library(cluster cluster ${sources})
