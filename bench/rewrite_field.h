// A field's coded groups (units and tables) and mesh written again with other container
// options (not its metadata or depth proxy): the same units stored another way, for benchmarks
// that compare storages. Header-only, as bench/analytic_field.h.
#pragma once

#include <memory>
#include <string>

#include "format/container/field_writer.h"
#include "slf/advanced.h"
#include "slf/field.h"

namespace slf::bench {

inline Status rewrite_field(const std::string& from, const std::string& to, const WriterOptions& options) {
  SLF_ASSIGN_OR_RETURN(std::unique_ptr<Field> field, Field::Open(from));
  SLF_ASSIGN_OR_RETURN(const TriangleMesh* mesh, field->mesh());
  const FieldDescription& d = field->description();
  SLF_ASSIGN_OR_RETURN(auto writer, FieldWriter::Create(to, d, options, mesh));
  const uint64_t groups = (d.unit_count + uint64_t(d.group_size) - 1) / uint64_t(d.group_size);
  for (uint64_t g = 0; g < groups; ++g) {
    SLF_ASSIGN_OR_RETURN(EncodedGroup group, advanced::encoded_group(*field, g));
    SLF_RETURN_IF_ERROR(writer->add_group(group));
  }
  return writer->finish();
}

}  // namespace slf::bench
