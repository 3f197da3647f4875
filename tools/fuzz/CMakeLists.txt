# Fuzz targets (../../fuzz), built only by tools/fuzz/run_fuzz.sh: it configures a clang build
# with -DANISO_TOOLS=fuzz and -fsanitize=fuzzer-no-link,address,undefined in its own folder.
add_executable(fuzz_read_particles ${PROJECT_SOURCE_DIR}/fuzz/fuzz_read_particles.cc)
target_link_libraries(fuzz_read_particles PRIVATE aniso_formats aniso_cache)
target_link_options(fuzz_read_particles PRIVATE -fsanitize=fuzzer)
