# slf_image: see the header files in this folder.
