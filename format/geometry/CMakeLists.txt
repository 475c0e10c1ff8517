# slf_geometry: see the header files in this folder.
