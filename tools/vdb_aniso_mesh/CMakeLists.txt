# vdb_aniso_mesh: the command-line surfacer (see main.cc and --help).
add_executable(vdb_aniso_mesh
  main.cc
  Options.cc
  FrameLoop.cc
  OutputCheck.cc
  StatsJson.cc
  ../common/InterruptHandler.cc
  ProgressFormat.cc
  TileRun.cc
  ../common/MemoryLimit.cc
  ../common/LoaderPages.cc)
# aniso_formats is named too: the readers are used here directly (readParticleFile);
# aniso_vdb_points adds .vdb PointDataGrid input (registered in main).
target_link_libraries(vdb_aniso_mesh PRIVATE aniso_job aniso_formats aniso_vdb_points nlohmann_json::nlohmann_json)
if(TARGET CLI11::CLI11)
  target_link_libraries(vdb_aniso_mesh PRIVATE CLI11::CLI11)
endif()
target_compile_definitions(vdb_aniso_mesh PRIVATE ANISO_VERSION="${PROJECT_VERSION}")
install(TARGETS vdb_aniso_mesh RUNTIME DESTINATION bin)
