# hdc_core: small building blocks shared by the other libraries: recycled buffers, atomic file
# writing, CSV field quoting and HTML escaping, the advisory folder lock, the parallel frame
# loop (TBB, private), the home thread for OpenMP work handed over from a thread pool, and the
# version and commit (build_info.h).
configure_file(build_info.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp @ONLY)
add_library(hdc_core STATIC
  ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp
  atomic_file.cpp
  buffer_pool.cpp
  csv.cpp
  directory_lock.cpp
  durable_lines.cpp
  file_names.cpp
  units_mixups.cpp
  for_each_frame.cpp
  home_thread.cpp
  html_escape.cpp
)
# Included as "core/..." (cmake/HdcIncludeRoot.cmake): no other library is visible here.
hdc_include_root(hdc_core core)
target_link_libraries(hdc_core PRIVATE TBB::tbb)

# hdc_hdf5: the one HDF5 lock and handle (apart from hdc_core, which needs no third party).
add_library(hdc_hdf5 STATIC
  hdf5_handle.cpp
)
# Its header is "core/hdf5_handle.h": the "core/" root comes with hdc_core.
target_link_libraries(hdc_hdf5 PUBLIC hdc_core hdf5::hdf5)
