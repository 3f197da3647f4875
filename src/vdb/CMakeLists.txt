# aniso_vdb: the OpenVDB stages (rasterise, mesh, level set, .vdb output) and the pipeline.
# OpenVDB headers are slow to compile (~50 s a TU on 2 cores): they stay in these few files.
aniso_add_library(aniso_vdb vdb
  RasteriseField.cc
  LeafBins.cc
  SplatRows.cc
  InteriorLeaves.cc
  MeshField.cc
  MeshLevelSet.cc
  ZhuBridson.cc
  SurfacePipeline.cc
  ReconstructSurface.cc
  VdbWriter.cc
  VelocityField.cc)
target_link_libraries(aniso_vdb PUBLIC aniso_surface aniso_io aniso_core OpenVDB::openvdb)
