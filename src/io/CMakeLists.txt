# aniso_io: output files without HDF5: atomic writes (every output of the project), OBJ and PLY.
aniso_add_library(aniso_io io
  AtomicFile.cc
  AtomicFileBuffer.cc
  ObjWriter.cc
  ShortestFloat.cc
  MeshSpill.cc
  PlyWriter.cc
  UsdaWriter.cc)
target_link_libraries(aniso_io PUBLIC aniso_surface aniso_core)
