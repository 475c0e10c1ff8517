slf_add_gtest(test_codec SOURCES test_unit_codec.cpp test_haar.cpp test_unit_layout.cpp
                      test_hard_cases.cpp test_vq.cpp
              LIBS slf_codec)
