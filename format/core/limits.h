// The one set of limits on what a .slf file may make a program that reads it spend: the
// reader (OpenOptions::limits, and slf_open_options through one conversion in the C API),
// the validator (validator::Limits adds only how it runs and reports), and the container's
// chunk parsers (decode_mesh_chunk, decode_proxy_chunk, parse_metadata). The struct itself is
// the installed slf/limits.h, because it is public API and nothing under format/ is
// installed; layers below the reader include it through this header so that there is one
// definition and one place that says which limits are the same idea.
//
// Not the same idea, and so kept apart: MeshLimits (format/mesh: one PLY/OBJ/Draco decode,
// whose caller picks the counts; the reader and the validator pass max_vertices/max_triangles
// for PMSH or the proxy's for prxy), ImageLimits, DepthMapLimits, LidLimits and SceneLimits
// (converter and scene inputs: image sizes, text and JSON file sizes, voxel counts; none of
// them bounds what a .slf file declares).
#pragma once

#include "slf/limits.h"
