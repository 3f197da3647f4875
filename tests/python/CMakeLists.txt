# The Python module (python/): pytest against the built module, with the CLI for the comparison
# on the same frame, and the Houdini SOP that meshes through it (houdini_examples/hou_mesh_points.py)
# with the stand-in hou of tests/houdini. Skipped (77) without pytest.
find_package(Python3 COMPONENTS Interpreter)  # the interpreter python/ built the module for
if(TARGET vdb_aniso_mesh_py AND TARGET vdb_aniso_mesh AND Python3_Interpreter_FOUND)
  add_test(NAME python.module
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_pytest.py ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python.module PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 LABELS python
    ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:vdb_aniso_mesh_py>;VAM_CLI=$<TARGET_FILE:vdb_aniso_mesh>")
endif()
