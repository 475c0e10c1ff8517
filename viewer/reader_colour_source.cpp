#include "viewer/reader_colour_source.h"

namespace slf {

StatusOr<LoadedField> open_field(const std::string& path, const OpenFieldOptions&) {
  return Unsupported("'" + path + "': this build's viewer is not yet connected to the reader");
}

}  // namespace slf
