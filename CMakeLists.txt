cmake_minimum_required(VERSION 3.22)
project(shields VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SHIELDS_NATIVE "Tune for the build machine (-march=native); off for portable binaries" OFF)
option(SHIELDS_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(SHIELDS_MPI "Build the MPI sweep driver" ON)
option(SHIELDS_OPENMP "Use OpenMP threads inside one run" ON)
option(SHIELDS_BUILD_TESTS "Build the tests" ON)
option(SHIELDS_BUILD_BENCH "Build the benchmarks" ON)
option(SHIELDS_PYTHON "Build the Python module (import shields; needs pybind11 and /usr/bin/python3)" ON)
option(SHIELDS_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; make fuzz)" OFF)

add_compile_options(-Wall -Wextra)
# No errno from libm: std::sqrt is one instruction (results are unchanged; nothing reads errno).
add_compile_options(-fno-math-errno)
# No FMA contraction, also in -march=native builds and in the engine's AVX2 clones: every build
# and every CPU gives the same bits.
add_compile_options(-ffp-contract=off)
if(SHIELDS_NATIVE)
  add_compile_options(-march=native)
endif()
if(SHIELDS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SHIELDS_FUZZ needs clang (cmake -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang)")
  endif()
  # Every library is instrumented for coverage and checked by the address and undefined-behaviour
  # sanitizers; only the fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SHIELDS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# The Python module (python/): pybind11 for /usr/bin/python3 (Debian's numpy, pandas, pytest), not
# whichever python3 comes first on PATH. Its static libraries are linked into a shared module, so
# everything is compiled position-independent (-fno-semantic-interposition keeps the inlining of a
# non-PIC build).
if(SHIELDS_PYTHON)
  if(NOT DEFINED PYTHON_EXECUTABLE)
    set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the shields module")
  endif()
  set(Python_EXECUTABLE ${PYTHON_EXECUTABLE})
  if(EXISTS ${PYTHON_EXECUTABLE})
    find_package(pybind11 2.6 CONFIG QUIET)
  endif()
  if(NOT pybind11_FOUND)
    message(STATUS "pybind11 or ${PYTHON_EXECUTABLE} not found: building without the Python module")
    set(SHIELDS_PYTHON OFF)
  endif()
endif()
if(SHIELDS_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 CONFIG QUIET)
find_package(GSL REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Threads REQUIRED)
if(SHIELDS_OPENMP)
  find_package(OpenMP REQUIRED)
endif()
if(SHIELDS_MPI)
  find_package(MPI COMPONENTS CXX)
  if(NOT MPI_FOUND)
    message(STATUS "MPI not found: building without the MPI sweep driver")
    set(SHIELDS_MPI OFF)
  endif()
endif()

set(SRC ${PROJECT_SOURCE_DIR}/src)
configure_file(${SRC}/shields/version.hpp.in ${PROJECT_BINARY_DIR}/generated/shields/version.hpp @ONLY)

# One static library per layer (docs/model.md, "Layers"), so that each layer builds and tests on its
# own and sees only the layers below it: shields_layer(LAYER LAYERS lower layers... LIBS external
# libraries...) makes shields_LAYER of src/shields/LAYER/*.cpp, linked to shields_<each lower
# layer>, and its include tree layers/LAYER/ in the build directory, where shields/ holds links to
# src/shields/LAYER and to every layer below it (LAYERS, and what they see, transitively) and
# nothing else: an include of a higher layer does not compile, a call into one does not link (each
# layer's tests link that layer alone, tests/CMakeLists.txt). layers/layers.txt lists what each
# layer sees; the test style.layers_agree checks it against scripts/check_layers.py.
set(SHIELDS_LAYER_ROOT ${PROJECT_BINARY_DIR}/layers)
file(WRITE ${SHIELDS_LAYER_ROOT}/layers.txt "")
function(shields_layer layer)
  cmake_parse_arguments(M "" "" "LAYERS;LIBS;DEFS" ${ARGN})
  set(visible ${layer})
  set(deps)
  foreach(lower ${M_LAYERS})
    get_property(below GLOBAL PROPERTY shields_layer_sees_${lower})
    if(NOT below)
      message(FATAL_ERROR "layer ${layer}: layer ${lower} is not declared before it")
    endif()
    list(APPEND visible ${below})
    list(APPEND deps shields_${lower})
  endforeach()
  list(REMOVE_DUPLICATES visible)
  list(SORT visible)
  set_property(GLOBAL PROPERTY shields_layer_sees_${layer} ${visible})
  file(APPEND ${SHIELDS_LAYER_ROOT}/layers.txt "${layer}: ${visible}\n")
  # The tree: a link per visible layer (links of layers no longer visible removed).
  set(tree ${SHIELDS_LAYER_ROOT}/${layer}/shields)
  file(MAKE_DIRECTORY ${tree})
  file(GLOB present LIST_DIRECTORIES true RELATIVE ${tree} ${tree}/*)
  foreach(entry ${present})
    if(NOT entry IN_LIST visible AND NOT entry STREQUAL "version.hpp")
      file(REMOVE ${tree}/${entry})
    endif()
  endforeach()
  foreach(v ${visible})
    file(CREATE_LINK ${SRC}/shields/${v} ${tree}/${v} SYMBOLIC)
  endforeach()
  file(CREATE_LINK ${PROJECT_BINARY_DIR}/generated/shields/version.hpp ${tree}/version.hpp SYMBOLIC)
  file(GLOB_RECURSE files CONFIGURE_DEPENDS ${SRC}/shields/${layer}/*.cpp)
  list(FILTER files EXCLUDE REGEX ".*/cli/main\\.cpp$")
  set(name shields_${layer})
  if(files)
    add_library(${name} STATIC ${files})
    set(scope PUBLIC)
  else()  # a layer with no sources
    add_library(${name} INTERFACE)
    set(scope INTERFACE)
  endif()
  target_include_directories(${name} ${scope} ${SHIELDS_LAYER_ROOT}/${layer})
  target_link_libraries(${name} ${scope} ${deps} ${M_LIBS})
  target_compile_definitions(${name} ${scope} ${M_DEFS})
endfunction()

set(core_deps PkgConfig::TOMLPP fmt::fmt nlohmann_json::nlohmann_json Threads::Threads)
if(SHIELDS_OPENMP)
  list(APPEND core_deps OpenMP::OpenMP_CXX)
endif()
set(core_defs)
if(SHIELDS_OPENMP)
  set(core_defs SHIELDS_HAVE_OPENMP=1)
endif()
set(sweep_libs SQLite::SQLite3)
set(sweep_defs)
if(SHIELDS_MPI)
  list(APPEND sweep_libs MPI::MPI_CXX)
  set(sweep_defs SHIELDS_HAVE_MPI=1)
endif()
# Bottom to top; scripts/check_layers.py holds the same table.
shields_layer(base LIBS fmt::fmt)  # error types, input files, durable writes
shields_layer(kernels LIBS fmt::fmt)
shields_layer(trajectory LAYERS base LIBS hdf5::hdf5 fmt::fmt)
if(SHIELDS_FUZZ)  # libFuzzer's convention; lowers the isolated HDF5 reader's limits
  target_compile_definitions(shields_trajectory PRIVATE FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION)
endif()
shields_layer(sqlite LAYERS base LIBS SQLite::SQLite3 fmt::fmt)
shields_layer(model LAYERS kernels base
              LIBS PkgConfig::TOMLPP fmt::fmt nlohmann_json::nlohmann_json)
shields_layer(engine LAYERS model kernels LIBS ${core_deps} DEFS ${core_defs})
shields_layer(io LAYERS engine model kernels trajectory)
shields_layer(run LAYERS io engine model kernels trajectory)
shields_layer(analysis LAYERS model sqlite
              LIBS GSL::gsl fmt::fmt nlohmann_json::nlohmann_json)
shields_layer(sweep LAYERS run io engine model kernels trajectory sqlite LIBS ${sweep_libs}
              DEFS ${sweep_defs})
shields_layer(cli LAYERS sweep analysis run io engine model kernels trajectory sqlite)
# shields_core: every layer up to the run (the Python module, benchmarks and fuzz targets).
add_library(shields_core INTERFACE)
target_link_libraries(shields_core INTERFACE shields_run)
# The build fails on an include that runs up the layers, with the file and line named (the
# compiler would say only that the header is not found).
find_program(SHIELDS_LAYER_PYTHON NAMES python3)
if(SHIELDS_LAYER_PYTHON)
  add_custom_target(check_layers ALL
                    COMMAND ${SHIELDS_LAYER_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py
                            ${SRC}
                    COMMENT "Checking the layers' includes (scripts/check_layers.py)")
  add_dependencies(shields_base check_layers)
  add_dependencies(shields_kernels check_layers)
else()
  message(STATUS "python3 not found: the layers' includes are not checked at build time")
endif()
add_executable(shields ${SRC}/shields/cli/main.cpp)
target_link_libraries(shields PRIVATE shields_cli)
set_target_properties(shields PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

include(GNUInstallDirs)
install(TARGETS shields RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# What the binary runs or reads beside itself (bin/../share/shields): render.py for `shields
# render`, the figure scripts and the plans for `shields reproduce`. No source path is compiled
# in: a build tree's binary finds them in the source tree above it (build/bin/../..).
install(FILES python/render.py DESTINATION ${CMAKE_INSTALL_DATADIR}/shields/python)
install(DIRECTORY python/figures/ DESTINATION ${CMAKE_INSTALL_DATADIR}/shields/python/figures
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
install(DIRECTORY examples/reproduce DESTINATION ${CMAKE_INSTALL_DATADIR}/shields/examples
        FILES_MATCHING PATTERN "*.toml")
if(SHIELDS_PYTHON)
  add_subdirectory(python)
endif()

if(SHIELDS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SHIELDS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SHIELDS_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
