aniso_add_test(test_vdb
  SOURCES test_Rasterise.cc test_RasteriseParts.cc test_KernelSetup.cc test_SurfaceShapes.cc test_Invariance.cc test_Velocity.cc test_VdbWriter.cc
          test_MeshLevelSet.cc test_DensityFog.cc test_AdaptiveMesh.cc test_LeafBuckets.cc test_ShellBlocks.cc test_MeshField.cc test_SeedBox.cc
          test_LeafBufferBytes.cc
  LIBS aniso_vdb)
target_include_directories(test_vdb PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
if(TARGET Blosc::blosc)  # vdb/LeafBufferBytes.h with Blosc, as src/vdb/CMakeLists.txt builds it
  target_link_libraries(test_vdb PRIVATE Blosc::blosc)
  target_compile_definitions(test_vdb PRIVATE ANISO_HAVE_BLOSC)
endif()

# The decimation of the smoothed mesh (surface/MeshDecimation.h) through the pipeline.
aniso_add_test(test_decimated_mesh SOURCES test_DecimatedMesh.cc LIBS aniso_vdb)
target_include_directories(test_decimated_mesh PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
aniso_add_test(test_external_frames SOURCES test_ExternalFrames.cc LIBS aniso_vdb aniso_formats)
target_include_directories(test_external_frames PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)

# OpenVDB points input: files written by OpenVDB's point conversion (VdbPointsSample, one
# OpenVDB TU shared with make_vdb_points, which the CLI tests use).
add_library(aniso_test_vdb_points STATIC VdbPointsSample.cc)
target_link_libraries(aniso_test_vdb_points PUBLIC aniso_core OpenVDB::openvdb)
target_include_directories(aniso_test_vdb_points PUBLIC ${PROJECT_SOURCE_DIR}/src)
aniso_add_test(test_vdb_points SOURCES test_VdbPointsReader.cc LIBS aniso_vdb_points aniso_test_vdb_points aniso_cache)

add_executable(make_vdb_points make_vdb_points.cc)
target_link_libraries(make_vdb_points PRIVATE aniso_test_vdb_points aniso_cache)
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND AND TARGET aniso_convert AND TARGET vdb_aniso_mesh)
  add_test(NAME vdb_points_cli
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/vdb_points_cli.py
      --maker $<TARGET_FILE:make_vdb_points> --convert $<TARGET_FILE:aniso_convert>
      --mesher $<TARGET_FILE:vdb_aniso_mesh> --work ${CMAKE_CURRENT_BINARY_DIR}/vdb_points_work)
  set_tests_properties(vdb_points_cli PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS cli)
endif()
aniso_add_test(test_tiled_surface SOURCES test_TiledSurface.cc test_TiledSpill.cc test_TileByTileRead.cc LIBS aniso_vdb aniso_formats)
target_include_directories(test_tiled_surface PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
# The library's entry points (vdb/ReconstructSurface.h, job/MeshFrame.h): no OpenVDB tools here.
aniso_add_test(test_reconstruct SOURCES test_ReconstructSurface.cc LIBS aniso_job)
target_include_directories(test_reconstruct PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
# The tiling chosen before stage 1 under a memory limit (vdb/TileChoice.h).
aniso_add_test(test_tile_choice SOURCES test_TileChoice.cc LIBS aniso_vdb)
target_include_directories(test_tile_choice PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
# The velocity lattice's row kernel: SSE2, AVX2 (where src/vdb builds it) and scalar bit for bit.
aniso_add_test(test_shepard_row SOURCES test_ShepardRow.cc LIBS aniso_vdb)
target_include_directories(test_shepard_row PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_definitions(test_shepard_row PRIVATE ANISO_HAVE_AVX2_SHEPARD)  # as src/vdb/CMakeLists.txt
endif()
