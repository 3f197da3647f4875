# Tests of aniso_cache: one GoogleTest executable, plus a check of written files against the
# ParaView/VisIt layout rules with tools/h5part_check.py (when h5py is available).
aniso_add_test(test_cache
  SOURCES test_H5PartCache.cc test_FramePattern.cc test_ParticleValidation.cc test_AtomicFile.cc test_Hdf5FileImage.cc
  LIBS aniso_cache hdf5::hdf5_cpp hdf5::hdf5)  # RawH5.h: HDF5 itself

# Sample files (good and bad) for the Python checker.
add_executable(h5part_write_sample h5part_write_sample.cc)
target_link_libraries(h5part_write_sample PRIVATE aniso_cache hdf5::hdf5_cpp hdf5::hdf5)

find_package(Python3 COMPONENTS Interpreter)
set(ANISO_H5PY_FOUND FALSE)
if(Python3_Interpreter_FOUND)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import h5py"
                  RESULT_VARIABLE _h5py_result OUTPUT_QUIET ERROR_QUIET)
  if(_h5py_result EQUAL 0)
    set(ANISO_H5PY_FOUND TRUE)
  endif()
endif()

if(ANISO_H5PY_FOUND)
  set(_dir ${CMAKE_CURRENT_BINARY_DIR}/h5part_samples)
  set(_check ${PROJECT_SOURCE_DIR}/tools/h5part_check.py)
  add_test(NAME h5part_samples_write COMMAND h5part_write_sample ${_dir})
  set_tests_properties(h5part_samples_write PROPERTIES FIXTURES_SETUP h5part_samples)

  foreach(good good_multi good_single)
    add_test(NAME h5part_check_${good} COMMAND ${Python3_EXECUTABLE} ${_check} ${_dir}/${good}.h5part)
    set_tests_properties(h5part_check_${good} PROPERTIES FIXTURES_REQUIRED h5part_samples)
  endforeach()
  # Each bad sample must be rejected (non-zero exit) with the matching message.
  foreach(bad_and_msg
      "padded|zero-padded" "start1|Step#0 missing" "time32|TimeValue.*float64" "timeattr|starts with"
      "mixed|same float type" "lengths|same length" "notime|no TimeValue")
    string(REPLACE "|" ";" _pair "${bad_and_msg}")
    list(GET _pair 0 _bad)
    list(GET _pair 1 _msg)
    add_test(NAME h5part_check_rejects_${_bad}
             COMMAND ${CMAKE_COMMAND} -DPY=${Python3_EXECUTABLE} -DSCRIPT=${_check}
                     -DFILE=${_dir}/bad_${_bad}.h5part -DEXPECT=${_msg}
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_failure.cmake)
    set_tests_properties(h5part_check_rejects_${_bad} PROPERTIES FIXTURES_REQUIRED h5part_samples)
  endforeach()

  # The h5py example of docs/cache_format.md writes a file that passes the checker and that our
  # reader reads with every attribute (variable-length UTF-8 strings as h5py writes them).
  add_test(NAME h5py_example_write
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/h5py_example.py ${_dir}/h5py_example.h5part)
  set_tests_properties(h5py_example_write PROPERTIES FIXTURES_SETUP h5py_example FIXTURES_REQUIRED h5part_samples)
  add_test(NAME h5py_example_check COMMAND ${Python3_EXECUTABLE} ${_check} ${_dir}/h5py_example.h5part)
  add_test(NAME h5py_example_read COMMAND h5part_write_sample --read ${_dir}/h5py_example.h5part)
  set_tests_properties(h5py_example_check PROPERTIES FIXTURES_REQUIRED h5py_example)
  set_tests_properties(h5py_example_read PROPERTIES FIXTURES_REQUIRED h5py_example
    PASS_REGULAR_EXPRESSION "step 0: 1000 particles, float32, time 0.458333, frame 12, radius 0.01, scene 'dam_break'")
else()
  message(STATUS "h5py not found: tools/h5part_check.py is not tested (pip install h5py numpy)")
endif()
