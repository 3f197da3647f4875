if(TARGET aniso_sph_lib)
  aniso_add_test(test_sph
    SOURCES test_scene.cc test_solver.cc test_neighbour_lists.cc test_run.cc test_validation.cc test_scene_size.cc SphTestUtil.cc
    LIBS aniso_sph_lib)
endif()

# aniso_sph's memory guard through the program (exit 4 at once for a scene too fine to hold).
if(TARGET aniso_sph)
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME aniso_sph_cli_memory-guard
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cli_sph_memory.py $<TARGET_FILE:aniso_sph>
        ${PROJECT_SOURCE_DIR}/scenes/dam_break.json ${CMAKE_CURRENT_BINARY_DIR}/cli_work/memory-guard)
    set_tests_properties(aniso_sph_cli_memory-guard PROPERTIES TIMEOUT 300 LABELS cli)
  endif()
endif()

# The aniso_sph command: bad scenes, a damaged checkpoint, --resume after a deleted frame.
if(TARGET aniso_sph)
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    foreach(name IN ITEMS corrupt-checkpoint scene-limits resume-deleted-frame)
      add_test(NAME sph_cli_${name}
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/sph_cli_test.py
          --exe $<TARGET_FILE:aniso_sph> --work ${CMAKE_CURRENT_BINARY_DIR}/cli_work/${name} ${name})
      set_tests_properties(sph_cli_${name} PROPERTIES TIMEOUT 300 LABELS cli)
    endforeach()
  endif()
endif()
