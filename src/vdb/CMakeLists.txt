# aniso_vdb: the OpenVDB stages (rasterise, mesh, level set, .vdb output) and the pipeline.
# OpenVDB headers are slow to compile (~50 s a TU on 2 cores): they stay in these few files.
aniso_add_library(aniso_vdb vdb
  RasteriseField.cc
  LeafBins.cc
  SplatRows.cc
  InteriorLeaves.cc
  MeshField.cc
  LeafBuckets.cc
  MeshLevelSet.cc
  ShellBlocks.cc
  ZhuBridson.cc
  SurfacePipeline.cc
  TiledSurface.cc
  ReconstructSurface.cc
  TilePartial.cc
  MergeTiles.cc
  VdbWriter.cc
  DensityFog.cc
  VelocityField.cc)
target_link_libraries(aniso_vdb PUBLIC aniso_surface aniso_io aniso_core OpenVDB::openvdb)

# aniso_vdb_points: the OpenVDB points reader (.vdb PointDataGrid -> ParticleFrame), registered
# with aniso_formats at run time (formats/ReaderRegistry.h): aniso_formats links no OpenVDB.
aniso_add_library(aniso_vdb_points vdb_points VdbPointsReader.cc)
target_link_libraries(aniso_vdb_points PUBLIC aniso_formats aniso_core OpenVDB::openvdb TBB::tbb)
