# vdb_preview.py end to end: a tiny cache, meshed to .vdb over 2 frames, rendered to PNGs and a
# contact sheet. Skipped (exit 77) where vdb_render or matplotlib is missing.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND AND TARGET vdb_aniso_mesh AND TARGET make_test_cache)
  add_test(NAME preview_frames
    COMMAND ${CMAKE_COMMAND} -E env bash ${CMAKE_CURRENT_SOURCE_DIR}/preview_test.sh
      $<TARGET_FILE:make_test_cache> $<TARGET_FILE:vdb_aniso_mesh> ${PROJECT_SOURCE_DIR}/tools/preview/vdb_preview.py
      ${CMAKE_CURRENT_BINARY_DIR}/work)
  set_tests_properties(preview_frames PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()
