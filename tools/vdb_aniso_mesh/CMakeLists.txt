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
# libopenvdb first on the link line (a link option precedes the libraries CMake orders after
# their users), so the first library of the loader's search order after the program: its 57,000
# start-up look-ups of its own symbols (of the process's 73,000) then skip the hash tables of our
# eight libraries (-7 % of the start-up's instructions: bench/profile.md "Process start-up").
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  target_link_options(vdb_aniso_mesh PRIVATE "LINKER:--push-state,--no-as-needed"
    "$<TARGET_LINKER_FILE:OpenVDB::openvdb>" "LINKER:--pop-state")
endif()
if(TARGET CLI11::CLI11)
  target_link_libraries(vdb_aniso_mesh PRIVATE CLI11::CLI11)
endif()
target_compile_definitions(vdb_aniso_mesh PRIVATE ANISO_VERSION="${PROJECT_VERSION}")
install(TARGETS vdb_aniso_mesh RUNTIME DESTINATION bin)
