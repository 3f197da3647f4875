# aniso_formats: readers for particle caches other tools write (classic BGEO, legacy VTK,
# PySPH HDF5), format detection by content, and dispatch to our H5Part cache reader and to
# readers registered at run time (OpenVDB points: src/vdb/VdbPointsReader, aniso_vdb_points).
add_library(aniso_formats STATIC
  ParticleFileReader.cc
  BgeoReader.cc
  VtkLegacyReader.cc
  PySphReader.cc
  ReaderArrays.cc
  ReaderRegistry.cc)
target_include_directories(aniso_formats PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(aniso_formats
  PUBLIC aniso_cache aniso_core ZLIB::ZLIB
  PRIVATE hdf5::hdf5_cpp hdf5::hdf5)
