# aniso_surface: the math of the method (stages 1-4 inputs), settings, mesh smoothing and output.
# No OpenVDB here, so its tests build in seconds.
add_library(aniso_surface STATIC
  SurfaceSettings.cc
  NeighbourhoodStats.cc
  AnisotropicKernel.cc
  Classification.cc
  FieldSplats.cc
  MeshSmoothing.cc
  ObjWriter.cc
  PlyWriter.cc)
target_link_libraries(aniso_surface PUBLIC aniso_core aniso_cache)
