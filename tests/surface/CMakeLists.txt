aniso_add_test(test_surface
  SOURCES test_Kernels.cc test_Statistics.cc test_BlockedStatistics.cc test_Classification.cc test_FieldSplats.cc test_BlockSplats.cc
          test_MeshSmoothing.cc test_EdgeSharpening.cc test_UsdaWriter.cc test_EdgeCollapse.cc
  LIBS aniso_surface aniso_io)
target_include_directories(test_surface PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
