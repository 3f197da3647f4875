aniso_add_test(test_vdb
  SOURCES test_Rasterise.cc test_RasteriseParts.cc test_SurfaceShapes.cc test_Invariance.cc test_Velocity.cc test_VdbWriter.cc
          test_MeshLevelSet.cc
  LIBS aniso_vdb)
target_include_directories(test_vdb PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)

aniso_add_test(test_external_frames SOURCES test_ExternalFrames.cc LIBS aniso_vdb aniso_formats)
target_include_directories(test_external_frames PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)

# The library's entry points (vdb/ReconstructSurface.h, job/MeshFrame.h): no OpenVDB tools here.
aniso_add_test(test_reconstruct SOURCES test_ReconstructSurface.cc LIBS aniso_job)
target_include_directories(test_reconstruct PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
