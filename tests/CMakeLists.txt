find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per layer: tests/<layer>/*.cpp -> test_<layer>.
function(shields_tests layer lib)
  file(GLOB files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*.cpp)
  if(NOT files)
    return()
  endif()
  add_executable(test_${layer} ${files})
  target_link_libraries(test_${layer} PRIVATE ${lib} GTest::gtest GTest::gtest_main)
  target_compile_definitions(test_${layer} PRIVATE
    SHIELDS_BINARY="$<TARGET_FILE:shields>"
    SHIELDS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SHIELDS_PYTHON="/usr/bin/python3")
  add_dependencies(test_${layer} shields)
  gtest_discover_tests(test_${layer} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${layer}"
                       TEST_PREFIX "${layer}.")
endfunction()

# Each layer's tests link that layer alone (and, through it, the layers below): an include or a
# call of a higher layer fails their build (CMakeLists.txt, shields_layer; docs/model.md "Layers").
shields_tests(kernels shields_kernels)
shields_tests(model shields_model)
shields_tests(engine shields_engine)
shields_tests(golden shields_engine)
shields_tests(trajectory shields_trajectory)
shields_tests(io shields_io)
shields_tests(friction shields_io)  # the spins in state files and trajectories
shields_tests(fluid shields_run)  # the coupled fluid through a checkpoint
shields_tests(protocols shields_run)
shields_tests(analysis "shields_analysis;shields_sweep")  # sweep: the catalog schema
shields_tests(sweep shields_sweep)
shields_tests(cli shields_cli)
# Hostile input, locks, exit statuses (issue 13); files named after where each fix lives.
shields_tests(reliability shields_cli)

# make_golden: rewrites tests/golden/data on purpose (tests/golden/golden.hpp).
add_executable(make_golden golden/gen/make_golden.cpp)
target_link_libraries(make_golden PRIVATE shields_engine)
target_compile_definitions(make_golden PRIVATE SHIELDS_BINARY="$<TARGET_FILE:shields>")
set_target_properties(make_golden PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# The Python module (python/shields): pytest files tests/python/test_*.py, one CTest test each,
# label `python`, with the module of this build tree on PYTHONPATH.
if(SHIELDS_PYTHON)
  file(GLOB python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(t ${python_tests})
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME python.${name}
             COMMAND ${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python.${name} PROPERTIES LABELS python ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SHIELDS_SOURCE_DIR=${PROJECT_SOURCE_DIR};SHIELDS_BINARY=${PROJECT_BINARY_DIR}/bin/shields;SHIELDS_BUILD_DIR=${PROJECT_BINARY_DIR};SHIELDS_PYTHON_INSTALL_DIR=${SHIELDS_PYTHON_INSTALL_DIR};CMAKE_COMMAND=${CMAKE_COMMAND}")
  endforeach()
  # pip's fresh path compiles the library in its own tree: minutes, so not in `make test`.
  set_tests_properties(python.test_pip_install_fresh PROPERTIES LABELS "python;long" TIMEOUT 3600)
endif()

# Code shape: no function under src/ or python/ longer than 120 lines (scripts/function_lengths.py).
find_program(SHIELDS_PYTHON3 python3)
if(SHIELDS_PYTHON3)
  add_test(NAME style.function_lengths
           COMMAND ${SHIELDS_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/function_lengths.py --max 120
                   ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/python)
  set_tests_properties(style.function_lengths PROPERTIES LABELS style)
  # Sources cite the repository's docs, and only docs that exist (scripts/doc_citations.py).
  add_test(NAME style.doc_citations
           COMMAND ${SHIELDS_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/doc_citations.py
                   ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/python ${PROJECT_SOURCE_DIR}/tests)
  set_tests_properties(style.doc_citations PROPERTIES LABELS style)
  # No include runs up the layers (scripts/check_layers.py; also a step of the build).
  add_test(NAME style.layers
           COMMAND ${SHIELDS_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py
                   ${PROJECT_SOURCE_DIR}/src)
  set_tests_properties(style.layers PROPERTIES LABELS style)
  # The layers the build gives each library (CMakeLists.txt, shields_layer) are those
  # scripts/check_layers.py allows.
  add_test(NAME style.layers_agree
           COMMAND ${SHIELDS_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py --cmake
                   ${PROJECT_BINARY_DIR}/layers/layers.txt)
  set_tests_properties(style.layers_agree PROPERTIES LABELS style)
endif()

# The libFuzzer harnesses of tests/fuzz, replayed over their committed corpora (seeds and every
# input a fuzzer found): label `fuzz`. Fuzzing itself is `make fuzz` (SHIELDS_FUZZ=ON, clang).
foreach(spec "fuzz_config:shields_core" "fuzz_plan:shields_sweep" "fuzz_checkpoint:shields_core"
             "fuzz_state_csv:shields_core" "fuzz_lammps_data:shields_core"
             "fuzz_frame_csv:shields_trajectory" "fuzz_h5md:shields_trajectory"
             "fuzz_vtk:shields_trajectory" "fuzz_pvd:shields_trajectory"
             "fuzz_lammps_dump:shields_trajectory")
  string(REPLACE ":" ";" parts "${spec}")
  list(GET parts 0 target)
  list(GET parts 1 lib)
  add_executable(replay_${target} fuzz/${target}.cpp fuzz/replay_main.cpp)
  target_link_libraries(replay_${target} PRIVATE ${lib})
  add_test(NAME fuzz.replay.${target}
           COMMAND replay_${target} ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/${target})
  set_tests_properties(fuzz.replay.${target} PROPERTIES LABELS fuzz)
endforeach()
