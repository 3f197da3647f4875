# aniso_sph_lib: the weakly compressible SPH simulator (scene files, solver, caches, resume).
aniso_add_library(aniso_sph_lib sph
  Json.cc
  SceneConfig.cc
  BoundaryParticles.cc
  ZOrder.cc
  TimeStep.cc
  RigidBody.cc
  WcsphSolver.cc
  WcsphFluid.cc
  WcsphBoundary.cc
  WcsphRigid.cc
  WcsphChecks.cc
  NeighbourLists.cc
  FrameWriter.cc
  Simulation.cc
  SceneSize.cc)
target_link_libraries(aniso_sph_lib PUBLIC aniso_core aniso_cache Eigen3::Eigen TBB::tbb)
# nlohmann-json is header-only and private to the .cc files: not part of the installed interface.
target_link_libraries(aniso_sph_lib PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
