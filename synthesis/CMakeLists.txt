# synthesis/: from an LPV plant to gain tables, and everything that runs, checks and serves them.
# One library per folder, each depending only on what it needs (docs/architecture.md):
#   core        gyrosyn::synthesis   Eigen, model, solvers (SLICOT through model)
#   simulation  gyrosyn::simulation  + core
#   formats     gyrosyn::formats     + nlohmann-json, matio, gnuplot (a program, at run time)
#   jobs        gyrosyn::jobs        + toml++ (job files), formats, simulation
#   sweep       gyrosyn::sweep       + jobs, threads
#   tuning      gyrosyn::tuning      + jobs, simulation, NLopt, threads
#   service     gyrosyn::service     + jobs, threads (no HTTP); service_http: + sockets (own HTTP)
#   cluster     gyrosyn::cluster     Slurm scripts and sbatch; the C++ library only
#   cli         the `gyrosyn` executable: CLI11 and printing
foreach(part core simulation formats jobs sweep tuning service cluster cli)
  add_subdirectory(${part})
endforeach()
