// Interpolated lookups blend a stencil's samples; shared by Field and FieldLevelOfDetail so
// both round and weight exactly alike. Straight alpha: colours are blended weighted by their
// alpha (premultiplied, then divided back), so a transparent or uncovered sample adds no colour.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "slf/field.h"

namespace slf::detail {

class StencilBlend {
 public:
  explicit StencilBlend(bool straight_alpha) : straight_(straight_alpha) {}
  void add(float weight, const uint8_t* rgba) {
    const float wc = straight_ ? weight * float(rgba[3]) / 255.0f : weight;
    for (int c = 0; c < 3; ++c) acc_[c] += wc * float(rgba[c]);
    acc_[3] += weight * float(rgba[3]);
    colour_weight_ += wc;
  }
  // The first `channels` components of out; the others are left as they are.
  void result(int channels, Rgba& out) const {
    float v[4] = {acc_[0], acc_[1], acc_[2], acc_[3]};
    if (straight_)
      for (int c = 0; c < 3; ++c) v[c] = colour_weight_ > 0 ? v[c] / colour_weight_ : 0.0f;
    for (int c = 0; c < channels; ++c) out[size_t(c)] = round_to_byte(v[c]);
  }

  // std::clamp(std::lround(v), 0, 255) without the libm call (lroundf is not inlined and was
  // a twentieth of an interpolated lookup): for 0 < v < 255, v + 0.5 is exact in double, so
  // truncating it rounds half away from zero as lround does; NaN and v <= 0 give 0, and v past
  // 255 saturates (lround's result is unspecified past long's range; blends of bytes stay in it).
  static uint8_t round_to_byte(float v) {
    if (!(v > 0.0f)) return 0;
    if (v >= 255.0f) return 255;
    return uint8_t(int(double(v) + 0.5));
  }

 private:
  bool straight_;
  float acc_[4] = {0, 0, 0, 0};
  float colour_weight_ = 0;
};

}  // namespace slf::detail
