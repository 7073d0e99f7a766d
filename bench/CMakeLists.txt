# Benchmarks live behind `shields bench`; the side-by-side LAMMPS comparison is bench/lammps/.

# bench_step: best-of-k timing and callgrind profiles of Simulation::step() (docs/performance.md).
add_executable(bench_step step_bench.cpp)
target_link_libraries(bench_step PRIVATE shields_core)
set_target_properties(bench_step PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
