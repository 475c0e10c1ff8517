// Stanford light field files (.lif): a text header ("LIF1.0" ... "endheader", padded, then
// one NUL byte) and a little-endian data section that starts at the byte after the NUL.
// Slab segments hold RGB/RGBA samples uncompressed or as VQ indices into a codebook segment.
// Layout details and the conventions chosen where sources are silent: spec/converters.md.
#pragma once

#include <cstdint>
#include <string>

#include "converters/lightpack.h"
#include "format/core/status.h"

namespace slf {

// Order of an uncompressed slab's samples. The original library keeps t fastest (as in its
// VQ codewords); some writers dump whole images instead (s fastest, row t after row t).
enum class LifSampleOrder : uint8_t { kTFastest, kSFastest };

struct LifReadOptions {
  LifSampleOrder order = LifSampleOrder::kTFastest;
  SlabConventions conventions;        // sample positions (the .lif does not say)
  uint64_t max_file_bytes = uint64_t(8) << 30;
  uint64_t max_header_bytes = 1 << 22;
  uint64_t max_samples = uint64_t(1) << 32;  // per slab
  int max_slabs = kLidMaxSlabId;
};

// Errors name the file and the header line or the data offset, e.g.
// "'x.lif' line 9: bgnchannel: size 100 != 3 * 4*4*8*8 samples".
StatusOr<LightPack> read_lif(const std::string& path, const LifReadOptions& options = {});

struct LifWriteOptions {
  LifSampleOrder order = LifSampleOrder::kTFastest;
  // Bytes reserved for the header, padded with spaces; the original writer reserved a fixed
  // size. 0: 2000 per slab, at least 4096. Too small a value is an error.
  uint64_t header_bytes = 0;
};

// Uncompressed slabs (8 bits per channel; wider samples are rounded). Atomic, deterministic.
Status write_lif(const std::string& path, const LightPack& pack, const LifWriteOptions& options = {});

}  // namespace slf
