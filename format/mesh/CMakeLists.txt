# slf_mesh: see the header files in this folder.
