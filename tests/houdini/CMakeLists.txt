# houdini_examples/aniso_houdini: Houdini points <-> our cache, and the vdb_aniso_mesh command,
# tested with h5py + numpy (Houdini itself is not needed). Exit 77 (SKIP) without h5py/numpy.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(houdini_bins)
  if(TARGET aniso_convert)
    list(APPEND houdini_bins --convert $<TARGET_FILE:aniso_convert>)
  endif()
  if(TARGET vdb_aniso_mesh)
    list(APPEND houdini_bins --mesher $<TARGET_FILE:vdb_aniso_mesh>)
  endif()
  add_test(NAME houdini_conversion
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_aniso_houdini.py ${houdini_bins}
      --work ${CMAKE_CURRENT_BINARY_DIR}/houdini_work)
  set_tests_properties(houdini_conversion PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS houdini)
endif()

# One TimeValue rule, (frame - 1) / fps: aniso_sph, aniso_convert and the Houdini export agree.
if(Python3_Interpreter_FOUND AND TARGET aniso_sph AND TARGET aniso_convert)
  set(time_bins --sph $<TARGET_FILE:aniso_sph> --convert $<TARGET_FILE:aniso_convert>)
  if(TARGET make_vdb_points)
    list(APPEND time_bins --vdb-maker $<TARGET_FILE:make_vdb_points>)
  endif()
  add_test(NAME houdini_time_value_rule
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/time_value_rule.py ${time_bins}
      --work ${CMAKE_CURRENT_BINARY_DIR}/time_value_work)
  set_tests_properties(houdini_time_value_rule PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS houdini)
endif()
