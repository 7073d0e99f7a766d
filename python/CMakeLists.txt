# The Python module `shields`: a package (python/shields/*.py) around the compiled extension
# shields._core (python/shields/src/*.cpp, pybind11), laid out in the build tree as
# build/python/shields/ (PYTHONPATH=build/python) and installed by `cmake --install`.
file(GLOB core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shields/src/*.cpp)
pybind11_add_module(shields_python_core MODULE NO_EXTRAS ${core_sources})
target_link_libraries(shields_python_core PRIVATE shields_sweep shields_analysis shields_core)
set(pkg ${PROJECT_BINARY_DIR}/python/shields)
set_target_properties(shields_python_core PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${pkg})
add_dependencies(shields_python_core shields)

execute_process(
  COMMAND ${PYTHON_EXECUTABLE} -c
    "import sys; v = sys.version_info; d = 'dist-packages' if any(p.endswith('dist-packages') for p in sys.path) else 'site-packages'; print(f'lib/python{v[0]}.{v[1]}/{d}')"
  OUTPUT_VARIABLE default_python_dir OUTPUT_STRIP_TRAILING_WHITESPACE)
set(SHIELDS_PYTHON_INSTALL_DIR ${default_python_dir} CACHE STRING
    "Where `cmake --install` puts the shields package, relative to the prefix")

file(GLOB py_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shields/*.py)
foreach(f ${py_sources})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${pkg}/${name} COPYONLY)
endforeach()
# Where the module finds the `shields` binary that runs each run of a sweep: this build's binary,
# or (installed) the binary installed with it, relative to the package (any --prefix).
set(SHIELDS_EXECUTABLE_PATH ${PROJECT_BINARY_DIR}/bin/shields)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/_build_info.py.in ${pkg}/_build_info.py @ONLY)
if(IS_ABSOLUTE ${SHIELDS_PYTHON_INSTALL_DIR})
  set(SHIELDS_EXECUTABLE_PATH ${CMAKE_INSTALL_FULL_BINDIR}/shields)
else()
  file(RELATIVE_PATH SHIELDS_EXECUTABLE_PATH /prefix/${SHIELDS_PYTHON_INSTALL_DIR}/shields
       /prefix/${CMAKE_INSTALL_BINDIR}/shields)
endif()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/_build_info.py.in
               ${PROJECT_BINARY_DIR}/python/install/_build_info.py @ONLY)

install(TARGETS shields_python_core LIBRARY DESTINATION ${SHIELDS_PYTHON_INSTALL_DIR}/shields)
install(FILES ${py_sources} ${PROJECT_BINARY_DIR}/python/install/_build_info.py
        DESTINATION ${SHIELDS_PYTHON_INSTALL_DIR}/shields)
