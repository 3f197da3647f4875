# aniso_convert: any supported particle file -> our H5Part cache.
add_executable(aniso_convert main.cc)
target_link_libraries(aniso_convert PRIVATE aniso_formats aniso_vdb_points)
if(TARGET CLI11::CLI11)
  target_link_libraries(aniso_convert PRIVATE CLI11::CLI11)
endif()
