# Tests of the vdb_aniso_mesh command and of its surface-library parts (settings, OBJ output).

# Unit tests: SurfaceSettings.cc, ObjWriter.cc and PlyWriter.cc (no OpenVDB: builds in seconds).
aniso_add_test(test_settings
  SOURCES test_settings.cc test_settings_table.cc test_obj_writer.cc test_shortest_float.cc test_mesh_spill.cc test_ply_writer.cc test_memory_limit.cc ../../tools/common/MemoryLimit.cc
    test_loader_pages.cc ../../tools/common/LoaderPages.cc
  LIBS aniso_surface aniso_io)

# End-to-end tests: run the built binary on tiny caches written by make_test_cache.
# The driver is cli_test.py; each test runs in its own folder under cli_work/.
# Golden --help text: golden/help.txt. After an intended change of the help text, regenerate:
#   <build>/tools/vdb_aniso_mesh/vdb_aniso_mesh --help > tests/tools/golden/help.txt
if(TARGET vdb_aniso_mesh AND TARGET aniso_cache)
  find_package(Python3 COMPONENTS Interpreter)
  add_executable(make_test_cache make_test_cache.cc)
  target_link_libraries(make_test_cache PRIVATE aniso_cache)
  if(Python3_Interpreter_FOUND)
    set(cli_tests
      help help-golden version usage-errors missing-input unwritable-output mesh-lattice
      frame-pattern multistep-file skip-existing stats-json stats-on-failure empty-frame
      missing-radius interrupt deterministic progress-format tiles tiles-h5part tiles-peak memory-peak)
    foreach(name IN LISTS cli_tests)
      add_test(NAME cli_${name}
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.py
          --exe $<TARGET_FILE:vdb_aniso_mesh>
          --maker $<TARGET_FILE:make_test_cache>
          --golden ${CMAKE_CURRENT_SOURCE_DIR}/golden/help.txt
          --work ${CMAKE_CURRENT_BINARY_DIR}/cli_work/${name}
          ${name})
      set_tests_properties(cli_${name} PROPERTIES TIMEOUT 600 LABELS cli)
    endforeach()
    set_tests_properties(cli_tiles-peak PROPERTIES TIMEOUT 1800)  # a 1e6-particle frame, twice
    # Farm tiles: --tile I/N tasks, then --merge == the untiled frame (tile_farm_test.py).
    foreach(name IN ITEMS merge-equals-untiled merge-refusals)
      add_test(NAME tile_farm_${name}
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tile_farm_test.py
          --exe $<TARGET_FILE:vdb_aniso_mesh> --work ${CMAKE_CURRENT_BINARY_DIR}/tile_farm_work/${name} ${name})
      set_tests_properties(tile_farm_${name} PROPERTIES TIMEOUT 900 LABELS cli)
    endforeach()
  endif()
endif()
