#include "scene/transfer_function.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace slf {

StatusOr<TransferFunction> TransferFunction::Create(std::vector<Point> points,
                                                    double reference_length) {
  if (points.empty()) return InvalidArgument("transfer function: needs at least one point");
  if (!(reference_length > 0.0) || !std::isfinite(reference_length))
    return InvalidArgument("transfer function: reference_length must be positive");
  for (size_t i = 0; i < points.size(); ++i) {
    const Point& p = points[i];
    const std::string where = "transfer function point " + std::to_string(i) + ": ";
    if (!std::isfinite(p.density)) return InvalidArgument(where + "density must be finite");
    if (i > 0 && !(p.density > points[i - 1].density))
      return InvalidArgument(where + "densities must increase strictly");
    if (!(p.opacity >= 0.0 && p.opacity <= 1.0))
      return InvalidArgument(where + "opacity must be in [0, 1]");
    for (int c = 0; c < 3; ++c)
      if (!(p.colour[c] >= 0.0f && p.colour[c] <= 1.0f))
        return InvalidArgument(where + "colour components must be in [0, 1]");
  }
  TransferFunction tf;
  tf.points_ = std::move(points);
  tf.reference_length_ = reference_length;
  return tf;
}

TransferFunction TransferFunction::PhantomDefault() {
  // Phantom densities (scene/phantom.cpp): air 0, skin 0.5, skull 2.0, brain 1.0-1.04.
  // Narrow ramps keep each tissue's class constant over its whole (piecewise-constant)
  // region; brain and ventricles stay clear so the skull reads as the paper's opaque bone.
  TransferFunction tf;
  tf.reference_length_ = 0.1;
  const glm::vec3 skin{0.93f, 0.72f, 0.60f}, bone{0.96f, 0.94f, 0.88f};
  tf.points_ = {
      {0.0, skin, 0.0},  {0.4, skin, 0.0},  {0.45, skin, 0.25}, {0.6, skin, 0.25},
      {0.65, skin, 0.0}, {1.5, bone, 0.0},  {1.6, bone, 1.0},
  };
  return tf;
}

double TransferFunction::sigma_of(double opacity) const {
  if (opacity <= 0.0) return 0.0;
  if (opacity >= 1.0) return std::numeric_limits<double>::infinity();
  return -std::log1p(-opacity) / reference_length_;
}

void TransferFunction::classify(double density, glm::vec3& colour, double& sigma) const {
  const auto& p = points_;
  if (!(density > p.front().density)) {  // also catches NaN
    colour = p.front().colour;
    sigma = sigma_of(p.front().opacity);
    return;
  }
  if (density >= p.back().density) {
    colour = p.back().colour;
    sigma = sigma_of(p.back().opacity);
    return;
  }
  auto it = std::upper_bound(p.begin(), p.end(), density,
                             [](double d, const Point& q) { return d < q.density; });
  const Point& b = *it;
  const Point& a = *(it - 1);
  const double f = (density - a.density) / (b.density - a.density);
  colour = a.colour + (b.colour - a.colour) * float(f);
  sigma = sigma_of(a.opacity + (b.opacity - a.opacity) * f);
}

double TransferFunction::max_sigma(double lo, double hi) const {
  if (hi < lo) std::swap(lo, hi);
  glm::vec3 c;
  double s_lo, s_hi;
  classify(lo, c, s_lo);
  classify(hi, c, s_hi);
  double best = std::max(s_lo, s_hi);
  // Piecewise linear: the maximum over an interval is at an end or at a control point.
  for (const Point& q : points_)
    if (q.density > lo && q.density < hi) best = std::max(best, sigma_of(q.opacity));
  return best;
}

}  // namespace slf
