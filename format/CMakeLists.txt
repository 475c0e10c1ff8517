# The bottom layers: no dependency on anything above format/.
add_subdirectory(core)       # Status, checked arithmetic, bytes, CRC-32C, files, threads, progress
add_subdirectory(geometry)   # directional and positional spheres
add_subdirectory(codec)      # unit images: Haar, significance maps, colour tables
add_subdirectory(image)      # PNG, TIFF, OpenEXR, SGI .rgb image files
add_subdirectory(mesh)       # PLY, OBJ, Draco triangle meshes
add_subdirectory(rays)       # rays, radiance sources, the camera: what sources and views share
add_subdirectory(container)  # the .slf file: chunks, writer (spec/slf.md)
