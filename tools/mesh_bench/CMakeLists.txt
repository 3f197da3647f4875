# mesh_bench: times every method and stage on generated or given frames (median of runs).
add_executable(mesh_bench main.cc)
target_link_libraries(mesh_bench PRIVATE aniso_vdb aniso_formats)
target_include_directories(mesh_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
# raster_rows: the rasterise stage's CPU seconds per row code (scalar, SSE2, AVX2), one thread.
add_executable(raster_rows raster_rows.cc)
target_link_libraries(raster_rows PRIVATE aniso_vdb aniso_formats)
