cmake_minimum_required(VERSION 3.18)
project(vdb_aniso_mesh VERSION 0.1.0 LANGUAGES C CXX)

# Build pitfalls of Debian 12's packages (the "pitfall N" comments below): docs/build.md.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ANISO_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(ANISO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ANISO_BUILD_BENCH "Build the Google Benchmark programs" ON)
# The library layers (src/*) are shared and position-independent by default, as installed;
# OFF builds them static (still PIC, so they link into a host's plug-in).
option(BUILD_SHARED_LIBS "Build the libraries of src/ as shared libraries" ON)
if(ANISO_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB CONFIG REQUIRED)                     # before OpenVDB (pitfall 3)
include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(FindOpenVDBModule)                            # pitfall 2: Debian's FindOpenVDB.cmake
find_package(OpenVDB REQUIRED)
# FindOpenVDB.cmake sets BUILD_SHARED_LIBS ON as a plain variable (for Boost), which hides the
# cache option above: -DBUILD_SHARED_LIBS=OFF gave shared libraries. Drop that variable.
unset(BUILD_SHARED_LIBS)
find_package(HDF5 REQUIRED COMPONENTS C CXX)          # needs project(... C CXX) (pitfall 4)
find_package(CLI11 CONFIG QUIET)
find_package(nlohmann_json 3.11 CONFIG REQUIRED)      # stats JSON, scene files, rigid-body files
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# Programs bind every symbol at start-up (-z now), like the libraries (cmake/AnisoLibrary.cmake).
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  set(CMAKE_EXE_LINKER_FLAGS "${CMAKE_EXE_LINKER_FLAGS} -Wl,-z,now")
endif()

# Library modules, one folder a pipeline concern (the layers: README "Using the library"). Only
# src/vdb includes OpenVDB headers. ANISO_MODULES lets a developer configure a subset while
# other modules are being written.
set(ANISO_MODULES "core;surface;io;cache;formats;vdb;job;sph" CACHE STRING "Library modules to build")
set(ANISO_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/vdb_aniso_mesh)
set(ANISO_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/VdbAnisoMesh)
# Installed programs find the installed libraries beside them.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
include(AnisoLibrary)
# Layers added after a build folder cached ANISO_MODULES: io under cache and vdb, job over vdb
# and formats (kept in dependency order).
if(NOT "io" IN_LIST ANISO_MODULES AND ("cache" IN_LIST ANISO_MODULES OR "vdb" IN_LIST ANISO_MODULES))
  list(INSERT ANISO_MODULES 1 io)
endif()
if(NOT "job" IN_LIST ANISO_MODULES AND "vdb" IN_LIST ANISO_MODULES AND "formats" IN_LIST ANISO_MODULES)
  list(APPEND ANISO_MODULES job)
endif()
set(ANISO_TOOLS "vdb_aniso_mesh;aniso_sph;aniso_convert;mesh_bench;bench" CACHE STRING "Programs to build")
foreach(module ${ANISO_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/CMakeLists.txt)
    add_subdirectory(src/${module})
  endif()
endforeach()
add_subdirectory(tools)
if(TARGET aniso_vdb)
  add_subdirectory(python)  # the Python module (pybind11), when pybind11 and Python's headers are found
endif()

# The CMake package: find_package(VdbAnisoMesh CONFIG) in an installed tree (tests/consumer).
include(CMakePackageConfigHelpers)
install(EXPORT VdbAnisoMeshTargets NAMESPACE VdbAnisoMesh:: DESTINATION ${ANISO_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/VdbAnisoMeshConfig.cmake.in
  ${PROJECT_BINARY_DIR}/VdbAnisoMeshConfig.cmake INSTALL_DESTINATION ${ANISO_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/VdbAnisoMeshConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)  # 0.x: a minor version may break the interface
install(FILES ${PROJECT_BINARY_DIR}/VdbAnisoMeshConfig.cmake ${PROJECT_BINARY_DIR}/VdbAnisoMeshConfigVersion.cmake
  cmake/FindOpenVDBModule.cmake DESTINATION ${ANISO_INSTALL_CMAKEDIR})

if(ANISO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
