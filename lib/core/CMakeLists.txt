# hdc_core: small building blocks shared by the other libraries (no third-party dependencies).
add_library(hdc_core STATIC
  buffer_pool.cpp
  csv.cpp
  html_escape.cpp
)
target_include_directories(hdc_core PUBLIC ${HDC_INCLUDE_DIRS})
