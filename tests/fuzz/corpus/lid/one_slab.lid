# LIF1.0
SLAB 0 front/obj
SLAB_UV
  -10 -10 10 1   0 0
   10 -10 10 1   1 0
   10  10 10 1   1 1
  -10  10 10 1   0 1
SLAB_ST
  -1.1 -1.1 0 1  0 0
   1.1 -1.1 0 1  1 0
   1.1  1.1 0 1  1 1
  -1.1  1.1 0 1  0 1
SAMPLES_UV 4 4
SAMPLES_ST 128 128
FORMAT RGB
slab 1 back/obj
slab_uv
  10 -10 10 0  0 0
  10 -10 -10 0 1 0
  10 10 -10 0  1 1
  10 10 10 0   0 1
SLAB_ST
  0 -1.1 1.1 1   0 0
  0 -1.1 -1.1 1  1 0
  0 1.1 -1.1 1   1 1
  0 1.1 1.1 1    0 1
SAMPLES_UV 2 2
SAMPLES_ST 8 8
FORMAT RGBA
