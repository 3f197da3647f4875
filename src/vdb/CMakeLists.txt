# aniso_vdb: the OpenVDB stages (rasterise, mesh, level set, .vdb output) and the pipeline.
# OpenVDB headers are slow to compile (~50 s a TU on 2 cores): they stay in these few files.
aniso_add_library(aniso_vdb vdb
  RasteriseField.cc
  LeafBins.cc
  SplatRows.cc
  KernelSetup.cc
  InteriorLeaves.cc
  MeshField.cc
  LeafMesher.cc
  LeafBuckets.cc
  MeshLevelSet.cc
  SeedBox.cc
  ShellBlocks.cc
  ZhuBridson.cc
  SurfacePipeline.cc
  MeshConsumerThread.cc
  TiledSurface.cc
  TileChoice.cc
  ReconstructSurface.cc
  TilePartial.cc
  MergeTiles.cc
  VdbWriter.cc
  DensityFog.cc
  VelocityField.cc)
target_link_libraries(aniso_vdb PUBLIC aniso_surface aniso_io aniso_core OpenVDB::openvdb)
# Blosc, as OpenVDB calls it, for the leaf buffers written without a stream (vdb/LeafBufferBytes.h);
# an OpenVDB built without Blosc leaves them to OpenVDB.
if(TARGET Blosc::blosc)
  target_link_libraries(aniso_vdb PRIVATE Blosc::blosc)
  target_compile_definitions(aniso_vdb PRIVATE ANISO_HAVE_BLOSC)
endif()
# The rasteriser's rows of 8 voxels also in AVX2 (vdb/SplatRowKernels.h), chosen at run time on
# processors that have it: only that file is compiled with -mavx2. No contraction to fused
# multiply-adds in either file, whatever the flags: every version gives the same bits.
set_source_files_properties(SplatRows.cc KernelSetup.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_sources(aniso_vdb PRIVATE SplatRowsAvx2.cc)
  set_source_files_properties(SplatRowsAvx2.cc PROPERTIES COMPILE_OPTIONS "-mavx2;-ffp-contract=off")
  set_source_files_properties(SplatRows.cc PROPERTIES COMPILE_DEFINITIONS ANISO_HAVE_AVX2_ROWS)
  # The velocity lattice's kernels (vdb/ShepardRow.h) likewise: ShepardRowAvx2.cc alone in AVX2.
  target_sources(aniso_vdb PRIVATE ShepardRowAvx2.cc)
  set_source_files_properties(ShepardRowAvx2.cc PROPERTIES COMPILE_OPTIONS "-mavx2;-ffp-contract=off")
  set_source_files_properties(VelocityField.cc PROPERTIES COMPILE_DEFINITIONS ANISO_HAVE_AVX2_SHEPARD)
  # The level set's seeds (vdb/SeedBox.h) likewise: SeedBoxAvx2.cc alone in AVX2, the same bits.
  target_sources(aniso_vdb PRIVATE SeedBoxAvx2.cc)
  set_source_files_properties(SeedBoxAvx2.cc PROPERTIES COMPILE_OPTIONS "-mavx2;-ffp-contract=off")
  set_source_files_properties(SeedBox.cc PROPERTIES COMPILE_DEFINITIONS ANISO_HAVE_AVX2_SEEDS COMPILE_OPTIONS -ffp-contract=off)
endif()

# aniso_vdb_points: the OpenVDB points reader (.vdb PointDataGrid -> ParticleFrame), registered
# with aniso_formats at run time (formats/ReaderRegistry.h): aniso_formats links no OpenVDB.
aniso_add_library(aniso_vdb_points vdb_points VdbPointsReader.cc)
target_link_libraries(aniso_vdb_points PUBLIC aniso_formats aniso_core OpenVDB::openvdb TBB::tbb)
