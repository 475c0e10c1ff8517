# slf_image: PNG (libspng), TIFF (libtiff), OpenEXR, SGI .rgb (own code). See spec/files.md.
pkg_check_modules(SPNG REQUIRED IMPORTED_TARGET GLOBAL spng)
add_library(slf_image STATIC image.cpp png.cpp tiff.cpp exr.cpp sgi.cpp)
target_link_libraries(slf_image PUBLIC slf_core PRIVATE PkgConfig::SPNG TIFF::TIFF OpenEXR::OpenEXR)
slf_target_defaults(slf_image)
