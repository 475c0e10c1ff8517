// Unit- and group-level access to an open Field, for tools inside this project (converters
// joining files without re-encoding, the GPU decoder, benchmarks, tests): the coded units as
// the codec sees them, and the directional sphere's geometry. Opt-in and NOT installed: it
// exposes format/ types (format/codec/unit_codec.h, format/geometry/directional_sphere.h),
// which are not part of the public API. Include slf/field.h for the public API.
#pragma once

#include <cstdint>

#include "format/codec/unit_codec.h"
#include "format/geometry/directional_sphere.h"
#include "slf/field.h"

namespace slf::advanced {

// The field's directional sphere (level, map, locate and stencil of directions).
const DirectionalSphere& directional_sphere(const Field& field);
// A checked view into the file's bytes; valid while the Field lives.
StatusOr<UnitView> unit_view(const Field& field, uint64_t unit);
StatusOr<UnitImage> decode_unit(const Field& field, uint64_t unit);
// Group j's units and table as the encoder produced them (for joining files without
// re-encoding: FieldWriter::add_group accepts it).
StatusOr<EncodedGroup> encoded_group(const Field& field, uint64_t group);

}  // namespace slf::advanced
