# aniso_formats: readers for particle caches other tools write (classic BGEO, legacy VTK,
# PySPH HDF5), format detection by content, and dispatch to our H5Part cache reader and to
# readers registered at run time (OpenVDB points: src/vdb/VdbPointsReader, aniso_vdb_points).
aniso_add_library(aniso_formats formats
  ParticleFileReader.cc
  BgeoReader.cc
  VtkLegacyReader.cc
  PySphReader.cc
  ReaderArrays.cc
  ReaderRegistry.cc)
target_link_libraries(aniso_formats
  PUBLIC aniso_cache aniso_core
  PRIVATE ZLIB::ZLIB hdf5::hdf5_cpp hdf5::hdf5)
