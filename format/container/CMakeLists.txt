# slf_container: see the header files in this folder.
