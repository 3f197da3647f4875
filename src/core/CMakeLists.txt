# aniso_core: particle frames, errors, frame checks, neighbour search, timing. No OpenVDB, no HDF5.
aniso_add_library(aniso_core core
  NeighbourGrid.cc
  CellStencil.cc
  StageTimer.cc
  ResourceUsage.cc
  ResidentPeak.cc
  MemoryBudget.cc
  FileProblem.cc
  ParticleValidation.cc
  TileParticleSource.cc
  Interruption.cc
  FreedMemory.cc
  CpuFeatures.cc)
target_include_directories(aniso_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
  $<INSTALL_INTERFACE:${ANISO_INSTALL_INCLUDEDIR}>)
target_link_libraries(aniso_core PUBLIC Eigen3::Eigen TBB::tbb Threads::Threads)
