slf_add_gtest(geometry_test SOURCES direction_test.cpp directional_test.cpp positional_test.cpp report_test.cpp
              LIBS slf_geometry)
