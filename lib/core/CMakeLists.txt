# hdc_core: small building blocks shared by the other libraries: recycled buffers, atomic file
# writing, the advisory folder lock, the parallel frame loop (TBB, private).
add_library(hdc_core STATIC
  atomic_file.cpp
  buffer_pool.cpp
  directory_lock.cpp
  for_each_frame.cpp
)
# Included as "core/...": only lib/ is on the path (the other libraries are not visible).
target_include_directories(hdc_core PUBLIC ${CMAKE_SOURCE_DIR}/lib)
target_link_libraries(hdc_core PRIVATE TBB::tbb)
