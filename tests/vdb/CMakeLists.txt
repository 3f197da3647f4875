aniso_add_test(test_vdb
  SOURCES test_Rasterise.cc test_SurfaceShapes.cc test_Invariance.cc test_Velocity.cc test_VdbWriter.cc
          test_MeshLevelSet.cc
  LIBS aniso_vdb)
target_include_directories(test_vdb PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)

aniso_add_test(test_external_frames SOURCES test_ExternalFrames.cc LIBS aniso_vdb aniso_formats)
target_include_directories(test_external_frames PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)

aniso_add_test(test_tiled_surface SOURCES test_TiledSurface.cc LIBS aniso_vdb aniso_formats)
target_include_directories(test_tiled_surface PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
