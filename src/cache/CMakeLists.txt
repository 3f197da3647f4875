# aniso_cache: H5Part particle caches (HDF5), frame patterns.
aniso_add_library(aniso_cache cache
  Hdf5Lock.cc
  H5PartCache.cc
  H5PartTileReader.cc
  Hdf5FileImage.cc
  FramePattern.cc)
target_link_libraries(aniso_cache PUBLIC aniso_io aniso_core PRIVATE hdf5::hdf5_cpp hdf5::hdf5)
