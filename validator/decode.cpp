// Exact-size zstd decoding and UTF-8 checking for the validator's own read path.
#include <zstd.h>

#include <algorithm>
#include <memory>

#include "validator/validator_internal.h"

namespace slf::validator {

DecodeResult decode_zstd_exact(const uint8_t* src, size_t size, uint8_t* out, uint64_t raw_length,
                               int window_log_max) {
  DecodeResult r;
  // One decoder per thread, reset for each frame (framed unit data decodes thousands).
  thread_local std::unique_ptr<ZSTD_DCtx, decltype(&ZSTD_freeDCtx)> ctx(ZSTD_createDCtx(), &ZSTD_freeDCtx);
  if (!ctx) {
    r.outcome = DecodeOutcome::kCorrupt;
    r.detail = "cannot create a zstd decoder";
    return r;
  }
  ZSTD_DCtx_reset(ctx.get(), ZSTD_reset_session_and_parameters);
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

ZstdExactReader::ZstdExactReader(const uint8_t* src, size_t size, uint64_t raw_length, int window_log_max)
    : src_(src), size_(size), raw_length_(raw_length) {
  ZSTD_DCtx* ctx = ZSTD_createDCtx();
  if (!ctx) {
    result_.outcome = DecodeOutcome::kCorrupt;
    result_.detail = "cannot create a zstd decoder";
    done_ = true;
    return;
  }
  ZSTD_DCtx_setParameter(ctx, ZSTD_d_windowLogMax, window_log_max);
  ctx_ = ctx;
}

ZstdExactReader::~ZstdExactReader() { ZSTD_freeDCtx(static_cast<ZSTD_DCtx*>(ctx_)); }

// decode_zstd_exact's loop, its output buffer [0, raw_length) cut into the callers' pieces.
size_t ZstdExactReader::read(uint8_t* out, size_t cap) {
  size_t total = 0;
  auto* ctx = static_cast<ZSTD_DCtx*>(ctx_);
  ZSTD_inBuffer in{src_, size_, in_pos_};
  uint8_t spill_byte = 0;
  while (!done_) {
    ZSTD_outBuffer main{out + total, size_t(std::min<uint64_t>(cap - total, raw_length_ - produced_)), 0};
    ZSTD_outBuffer spill{&spill_byte, 1, 0};
    ZSTD_outBuffer* o = &spill;
    if (produced_ < raw_length_) {
      if (main.size == 0) break;  // the caller's piece is full
      o = &main;
    }
    const size_t in_before = in.pos;
    const size_t ret = ZSTD_decompressStream(ctx, o, &in);
    produced_ += main.pos;
    total += main.pos;
    if (ZSTD_isError(ret)) {
      result_.outcome = DecodeOutcome::kCorrupt;
      result_.detail = ZSTD_getErrorName(ret);
      result_.produced = produced_;
      done_ = true;
    } else if (spill.pos > 0) {
      result_.outcome = DecodeOutcome::kTooLong;
      result_.produced = produced_ + 1;
      done_ = true;
    } else if (ret == 0) {  // the frame is complete
      result_.produced = produced_;
      result_.consumed = in.pos;
      if (produced_ < raw_length_) result_.outcome = DecodeOutcome::kTooShort;
      else if (in.pos < in.size) result_.outcome = DecodeOutcome::kTrailing;
      done_ = true;
    } else if (in.pos == in_before && o->pos == 0) {
      result_.outcome = DecodeOutcome::kCorrupt;
      result_.detail = "the frame ends early";
      result_.produced = produced_;
      done_ = true;
    }
  }
  in_pos_ = in.pos;
  return total;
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
