# One test folder per library module; each adds its own GoogleTest executables.
# aniso_add_test(NAME SOURCES... LIBS ...) builds NAME and registers its tests with ctest.
function(aniso_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    ANISO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    ANISO_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    ANISO_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

foreach(module ${ANISO_MODULES} tools hardcases preview farm houdini bench usd python)
  # Folders that drive the programs need vdb_aniso_mesh.
  if(module MATCHES "^(tools|preview|farm|houdini|bench|usd)$" AND NOT "vdb_aniso_mesh" IN_LIST ANISO_TOOLS)
    continue()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

# The repository stands alone: no file refers to a folder outside the checkout (issue 15), and the
# in-repo test data (tests/data) is present.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME repo.self_contained
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/self_contained.py ${PROJECT_SOURCE_DIR})
endif()
# Every shell script passes shellcheck at severity warning (issue 16); SKIP without shellcheck.
add_test(NAME repo.shellcheck COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/shellcheck.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(repo.shellcheck PROPERTIES SKIP_RETURN_CODE 77)

# The shared libraries export only the aniso:: API (cmake/AnisoExports.map: start-up time,
# bench/profile.md "Process start-up").
if(Python3_Interpreter_FOUND AND BUILD_SHARED_LIBS AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  get_property(libraries GLOBAL PROPERTY ANISO_LIBRARIES)  # cmake/AnisoLibrary.cmake
  list(TRANSFORM libraries REPLACE "(.+)" "$<TARGET_FILE:\\1>" OUTPUT_VARIABLE shared_libraries)
  add_test(NAME library.exports
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/library_exports.py ${shared_libraries})
  set_tests_properties(library.exports PROPERTIES SKIP_RETURN_CODE 77 LABELS library)
endif()

# The installed library: tests/consumer (an out-of-tree CMake project) is configured against
# `cmake --install` of this build in a fresh prefix, built and run (issue 15, point 2). Not in
# the sanitizer build (the installed libraries would need the sanitizer runtime in the consumer).
if(NOT ANISO_SANITIZE AND TARGET aniso_job)
  add_test(NAME library.consumer
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work "-DGENERATOR=${CMAKE_GENERATOR}"
      -DCXX_COMPILER=${CMAKE_CXX_COMPILER} "-DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}"
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
  set_tests_properties(library.consumer PROPERTIES TIMEOUT 600 LABELS library)
endif()
