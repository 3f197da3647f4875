# aniso_surface: the math of the method (stages 1-4 inputs), settings, mesh smoothing. No file
# I/O, no HDF5, no OpenVDB here, so its tests build in seconds.
aniso_add_library(aniso_surface surface
  SurfaceSettings.cc
  SettingsTable.cc
  SurfaceMemory.cc
  NeighbourhoodStats.cc
  NeighbourSums.cc
  AnisotropicKernel.cc
  Classification.cc
  FieldSplats.cc
  MeshSmoothing.cc
  EdgeSharpening.cc
  MeshDecimation.cc
  EdgeCollapse.cc)
target_link_libraries(aniso_surface PUBLIC aniso_core PRIVATE TBB::tbb)

# The inner loops of the statistics stage also in AVX2 (surface/SumsKernel.h), chosen at run
# time on processors that have it: only that file is compiled with -mavx2.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_sources(aniso_surface PRIVATE NeighbourSumsAvx2.cc)
  set_source_files_properties(NeighbourSumsAvx2.cc PROPERTIES COMPILE_OPTIONS -mavx2)
  set_source_files_properties(NeighbourSums.cc PROPERTIES COMPILE_DEFINITIONS ANISO_HAVE_AVX2_SUMS)
endif()
