# aniso_job: the per-frame job of a program: read a particle file, check it, resolve the
# settings, reconstruct, write the .vdb / .obj / .ply (what vdb_aniso_mesh does for each frame).
aniso_add_library(aniso_job job
  MeshFrame.cc
  TileByTileRead.cc
  UsdOutput.cc)
target_link_libraries(aniso_job PUBLIC aniso_vdb aniso_formats aniso_io aniso_core)
