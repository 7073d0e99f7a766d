# libFuzzer targets (SHIELDS_FUZZ=ON with clang; `make fuzz` builds and runs them). Each reads
# one kind of untrusted input; tests/fuzz/corpus/<target>/ holds its seed corpus.
function(shields_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endfunction()

shields_fuzz_target(fuzz_config shields_core)
shields_fuzz_target(fuzz_plan shields_sweep)
shields_fuzz_target(fuzz_checkpoint shields_core)
shields_fuzz_target(fuzz_state_csv shields_core)
shields_fuzz_target(fuzz_lammps_data shields_core)
shields_fuzz_target(fuzz_frame_csv shields_trajectory)
shields_fuzz_target(fuzz_h5md shields_trajectory)
shields_fuzz_target(fuzz_vtk shields_trajectory)
shields_fuzz_target(fuzz_pvd shields_trajectory)
shields_fuzz_target(fuzz_lammps_dump shields_trajectory)
