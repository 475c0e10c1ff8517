slf_add_gtest(core_test SOURCES core_test.cpp LIBS slf_core)
