# vdb_aniso_mesh --usd and tools/usd/usd_sequence.py, read back with Pixar's usd-core (PyPI,
# installed by tools/setup.sh). Exit 77 (SKIP, with the reason) only when usd-core is missing.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND AND TARGET aniso_sph)
  foreach(name IN ITEMS frames sequence options)
    add_test(NAME usd_${name}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/usd_test.py
        --exe $<TARGET_FILE:vdb_aniso_mesh>
        --sim $<TARGET_FILE:aniso_sph>
        --scene ${PROJECT_SOURCE_DIR}/tests/farm/tiny_scene.json
        --sequence ${PROJECT_SOURCE_DIR}/tools/usd/usd_sequence.py
        --work ${CMAKE_CURRENT_BINARY_DIR}/usd_work/${name}
        ${name})
    set_tests_properties(usd_${name} PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS usd)
  endforeach()
endif()
