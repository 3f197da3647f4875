# aniso_formats: readers for particle caches other tools write (classic BGEO, legacy VTK,
# PySPH HDF5), format detection by content, and dispatch to our H5Part cache reader.
aniso_add_library(aniso_formats formats
  ParticleFileReader.cc
  BgeoReader.cc
  VtkLegacyReader.cc
  PySphReader.cc
  ReaderArrays.cc)
target_link_libraries(aniso_formats
  PUBLIC aniso_cache aniso_core
  PRIVATE ZLIB::ZLIB hdf5::hdf5_cpp hdf5::hdf5)
