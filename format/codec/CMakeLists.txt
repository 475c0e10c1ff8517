# slf_codec: see the header files in this folder.
