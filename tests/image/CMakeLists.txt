find_package(ZLIB REQUIRED)
slf_add_gtest(image_test SOURCES image_test.cpp formats_test.cpp
              LIBS slf_image ZLIB::ZLIB TIFF::TIFF OpenEXR::OpenEXR PkgConfig::SPNG)
