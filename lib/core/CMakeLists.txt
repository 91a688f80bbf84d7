# hdc_core: small building blocks shared by the other libraries (no third-party dependencies).
add_library(hdc_core STATIC
  buffer_pool.cpp
)
target_include_directories(hdc_core PUBLIC ${HDC_INCLUDE_DIRS})

# hdc_hdf5: the one HDF5 lock and handle (apart from hdc_core, which needs no third party).
add_library(hdc_hdf5 STATIC
  hdf5_handle.cpp
)
target_include_directories(hdc_hdf5 PUBLIC ${HDC_INCLUDE_DIRS})
target_link_libraries(hdc_hdf5 PUBLIC hdf5::hdf5)
