hdc_add_gtest(hdc_core_tests
  SOURCES buffer_pool_test.cpp text_formats_test.cpp for_each_frame_test.cpp atomic_file_test.cpp
    directory_lock_test.cpp home_thread_test.cpp
  LIBS hdc_core
  PCH test_plain)
