// Exact-size zstd decoding and UTF-8 checking for the validator's own read path.
#include <zstd.h>

#include <memory>

#include "validator/validator_internal.h"

namespace slf::validator {

DecodeResult decode_zstd_exact(const uint8_t* src, size_t size, uint8_t* out, uint64_t raw_length,
                               int window_log_max) {
  DecodeResult r;
  std::unique_ptr<ZSTD_DCtx, decltype(&ZSTD_freeDCtx)> ctx(ZSTD_createDCtx(), &ZSTD_freeDCtx);
  if (!ctx) {
    r.outcome = DecodeOutcome::kCorrupt;
    r.detail = "cannot create a zstd decoder";
    return r;
  }
  ZSTD_DCtx_setParameter(ctx.get(), ZSTD_d_windowLogMax, window_log_max);
  ZSTD_inBuffer in{src, size, 0};
  ZSTD_outBuffer main{out, size_t(raw_length), 0};
  uint8_t spill_byte = 0;
  ZSTD_outBuffer spill{&spill_byte, 1, 0};
  for (;;) {
    ZSTD_outBuffer* o = main.pos < main.size ? &main : &spill;
    const size_t in_before = in.pos, out_before = o->pos;
    const size_t ret = ZSTD_decompressStream(ctx.get(), o, &in);
    if (ZSTD_isError(ret)) {
      r.outcome = DecodeOutcome::kCorrupt;
      r.detail = ZSTD_getErrorName(ret);
      r.produced = main.pos;
      return r;
    }
    if (spill.pos > 0) {
      r.outcome = DecodeOutcome::kTooLong;
      r.produced = main.pos + 1;
      return r;
    }
    if (ret == 0) break;  // the frame is complete
    if (in.pos == in_before && o->pos == out_before) {
      r.outcome = DecodeOutcome::kCorrupt;
      r.detail = "the frame ends early";
      r.produced = main.pos;
      return r;
    }
  }
  r.produced = main.pos;
  r.consumed = in.pos;
  if (main.pos < main.size) r.outcome = DecodeOutcome::kTooShort;
  else if (in.pos < in.size) r.outcome = DecodeOutcome::kTrailing;
  return r;
}

bool valid_utf8(std::string_view s) {
  const auto* p = reinterpret_cast<const uint8_t*>(s.data());
  const size_t n = s.size();
  size_t i = 0;
  while (i < n) {
    const uint8_t b = p[i];
    if (b < 0x80) { ++i; continue; }
    int extra;
    uint32_t cp, min;
    if ((b & 0xE0) == 0xC0) { extra = 1; cp = b & 0x1F; min = 0x80; }
    else if ((b & 0xF0) == 0xE0) { extra = 2; cp = b & 0x0F; min = 0x800; }
    else if ((b & 0xF8) == 0xF0) { extra = 3; cp = b & 0x07; min = 0x10000; }
    else return false;
    if (n - i <= size_t(extra)) return false;
    for (int k = 1; k <= extra; ++k) {
      if ((p[i + k] & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (p[i + k] & 0x3F);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    i += size_t(extra) + 1;
  }
  return true;
}

}  // namespace slf::validator
