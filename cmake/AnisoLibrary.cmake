# aniso_add_library(NAME EXPORT_NAME SOURCES...): one library layer of src/. Position-independent
# (so it links into a host's shared plug-in), shared unless BUILD_SHARED_LIBS is OFF, versioned
# (libNAME.so.MAJOR.MINOR), exported as VdbAnisoMesh::EXPORT_NAME and installed with the headers
# of its folder under include/vdb_aniso_mesh/<folder>/, so that `#include "core/Errors.h"` reads
# the same in the tree and in an installed copy.
function(aniso_add_library name export_name)
  add_library(${name} ${ARGN})
  add_library(VdbAnisoMesh::${export_name} ALIAS ${name})
  set_property(GLOBAL APPEND PROPERTY ANISO_LIBRARIES ${name})  # every layer, for tests/library.exports
  set_target_properties(${name} PROPERTIES
    POSITION_INDEPENDENT_CODE ON
    EXPORT_NAME ${export_name}
    VERSION ${PROJECT_VERSION}
    SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  # No interposition of the library's own functions: calls within a layer stay direct (and
  # inlinable), as in the static build.
  target_compile_options(${name} PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-semantic-interposition>)
  # Every symbol bound at start-up (-z now) rather than at its first call: the symbol tables
  # the loader reads (ours, libopenvdb's) are read before main, which releases their pages
  # (tools/common/LoaderPages.h), instead of being paged back in by lazy binding during the run
  # (2 MiB of the resident set at fluid_cube f8's peak: bench/memory.md).
  get_target_property(type ${name} TYPE)
  if(type STREQUAL "SHARED_LIBRARY" AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
    target_link_options(${name} PRIVATE "LINKER:-z,now")
    # Only the aniso:: API exported (cmake/AnisoExports.map): the template instantiations of
    # OpenVDB & co. bind inside the library at link time instead of by the loader at every
    # start (libaniso_vdb: 8,205 -> ~580 dynamic symbols, 9,288 -> ~1,350 symbol look-ups;
    # bench/profile.md "Process start-up").
    set(map ${PROJECT_SOURCE_DIR}/cmake/AnisoExports.map)
    target_link_options(${name} PRIVATE "LINKER:--version-script=${map}")
    set_property(TARGET ${name} APPEND PROPERTY LINK_DEPENDS ${map})
  endif()
  get_filename_component(folder ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  install(TARGETS ${name} EXPORT VdbAnisoMeshTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${ANISO_INSTALL_INCLUDEDIR}/${folder}
    FILES_MATCHING PATTERN "*.h")
endfunction()
