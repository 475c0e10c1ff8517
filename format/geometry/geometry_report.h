// Tables of the directional and positional spheres, for `slf info --geometry`.
#pragma once

#include <ostream>

namespace slf {

// Directional levels 0-8 (directions per sphere, array size, leaf solid-angle spread for
// both maps) and, per positional base and level, vertex and triangle counts and the
// coherence of the vertex order. json = true writes one JSON document instead of text.
void write_geometry_report(std::ostream& out, bool json);

}  // namespace slf
