# Command-line programs, one folder each (ANISO_TOOLS in the top-level CMakeLists).
foreach(tool ${ANISO_TOOLS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${tool}/CMakeLists.txt)
    if(NOT tool MATCHES "bench" OR ANISO_BUILD_BENCH)
      add_subdirectory(${tool})
    endif()
  endif()
endforeach()
