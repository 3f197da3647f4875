# Farm scripts (tools/farm): a scheduler-free test, Open Job Description (openjd-cli) and a real
# one-node SLURM cluster on loopback. The last two exit 77 (SKIP) where the tool is missing and
# cannot be installed (SLURM: needs root and apt-get; about 10-40 s to install slurm-wlm).
find_package(Python3 COMPONENTS Interpreter)
if(TARGET vdb_aniso_mesh AND TARGET aniso_sph AND Python3_Interpreter_FOUND)
  set(farm_bins --sim $<TARGET_FILE:aniso_sph> --mesher $<TARGET_FILE:vdb_aniso_mesh>)
  add_test(NAME farm_scripts
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/farm_scripts_test.py ${farm_bins}
      --work ${CMAKE_CURRENT_BINARY_DIR}/farm_work/scripts)
  add_test(NAME farm_openjd
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/openjd_test.sh ${farm_bins}
      --work ${CMAKE_CURRENT_BINARY_DIR}/farm_work/openjd)
  add_test(NAME farm_slurm
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh ${farm_bins}
      --work ${CMAKE_CURRENT_BINARY_DIR}/farm_work/slurm)
  add_test(NAME farm_openjd_tiles
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/openjd_tiles_test.sh ${farm_bins}
      --work ${CMAKE_CURRENT_BINARY_DIR}/farm_work/openjd_tiles)
  add_test(NAME farm_slurm_tiles
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_tiles_test.sh ${farm_bins}
      --work ${CMAKE_CURRENT_BINARY_DIR}/farm_work/slurm_tiles)
  set_tests_properties(farm_scripts farm_openjd farm_openjd_tiles farm_slurm farm_slurm_tiles PROPERTIES TIMEOUT 300 LABELS farm)
  set_tests_properties(farm_openjd farm_openjd_tiles farm_slurm farm_slurm_tiles PROPERTIES SKIP_RETURN_CODE 77)
  # The SLURM tests run their own daemons and jobs on every core: not beside other tests.
  set_tests_properties(farm_slurm farm_slurm_tiles PROPERTIES RUN_SERIAL TRUE)
endif()
