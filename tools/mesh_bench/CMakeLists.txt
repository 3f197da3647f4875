# mesh_bench: times every method and stage on generated or given frames (median of runs).
add_executable(mesh_bench main.cc)
target_link_libraries(mesh_bench PRIVATE aniso_vdb aniso_formats)
target_include_directories(mesh_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
# raster_rows: the rasterise stage's CPU seconds per row code (scalar, SSE2, AVX2), one thread.
add_executable(raster_rows raster_rows.cc)
target_link_libraries(raster_rows PRIVATE aniso_vdb aniso_formats)
# smooth_stage: the smooth mesh stage's seconds alone on a frame's mesh, with a hash of its result.
add_executable(smooth_stage smooth_stage.cc)
target_link_libraries(smooth_stage PRIVATE aniso_vdb aniso_formats)
# shortest_float_check: writeShortestFloat against std::to_chars on every float of its fast range.
add_executable(shortest_float_check shortest_float_check.cc)
target_link_libraries(shortest_float_check PRIVATE aniso_io TBB::tbb)
# obj_stage: writeObj alone on a mesh read from an OBJ, CPU and wall seconds per write.
add_executable(obj_stage obj_stage.cc)
target_link_libraries(obj_stage PRIVATE aniso_io TBB::tbb)
# decimate_stage: the decimate stage alone on a mesh read from an OBJ, CPU and wall seconds.
add_executable(decimate_stage decimate_stage.cc)
target_link_libraries(decimate_stage PRIVATE aniso_surface aniso_io TBB::tbb)
