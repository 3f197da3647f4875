# mesh_bench: times every method and stage on generated or given frames (median of runs).
add_executable(mesh_bench main.cc)
target_link_libraries(mesh_bench PRIVATE aniso_vdb aniso_formats)
target_include_directories(mesh_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
