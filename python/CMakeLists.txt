# The Python module `vdb_aniso_mesh` (pybind11): numpy arrays in, the surface out, for the python3
# on PATH (the one tools/setup.sh installs numpy, h5py and pytest for). Built into
# <build>/python, so that `PYTHONPATH=<build>/python python3 -c "import vdb_aniso_mesh"` works;
# tools/setup.sh puts that folder on the interpreter's path (a .pth file).
if(ANISO_SANITIZE)  # the module would need the sanitizer runtime preloaded into python3
  return()
endif()
find_program(ANISO_PYTHON_ON_PATH python3)
if(ANISO_PYTHON_ON_PATH AND NOT Python3_EXECUTABLE)
  set(Python3_EXECUTABLE ${ANISO_PYTHON_ON_PATH})
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG)
if(NOT Python3_Development.Module_FOUND OR NOT pybind11_FOUND)
  message(STATUS "python/: no Python headers or pybind11 (pybind11-dev python3-dev): module not built")
  return()
endif()

pybind11_add_module(vdb_aniso_mesh_py vdb_aniso_mesh_py.cc PythonSettings.cc)
set_target_properties(vdb_aniso_mesh_py PROPERTIES
  OUTPUT_NAME vdb_aniso_mesh
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(vdb_aniso_mesh_py PRIVATE aniso_vdb aniso_surface aniso_core TBB::tbb)
target_compile_definitions(vdb_aniso_mesh_py PRIVATE ANISO_VERSION="${PROJECT_VERSION}")
