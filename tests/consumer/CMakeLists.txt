# An out-of-tree program built against an installed vdb_aniso_mesh (issue 15, point 2): what a
# studio's plug-in does. Built and run by the ctest `library.consumer` (run_consumer.cmake).
cmake_minimum_required(VERSION 3.18)
project(vdb_aniso_mesh_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(VdbAnisoMesh 0.1 CONFIG REQUIRED)
add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE VdbAnisoMesh::vdb)
