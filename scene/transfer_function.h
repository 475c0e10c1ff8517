// Classification of a density into colour and extinction: piecewise linear in density
// between control points, constant beyond the first and last (spec/scene.md).
#pragma once

#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "format/core/status.h"

namespace slf {

class TransferFunction {
 public:
  struct Point {
    double density = 0.0;
    glm::vec3 colour{1.0f};
    // Fraction of light a slab `reference_length` thick absorbs, in [0, 1]; 1 is opaque.
    double opacity = 0.0;
  };

  // Points sorted by strictly increasing density; opacity in [0, 1]; reference_length > 0.
  static StatusOr<TransferFunction> Create(std::vector<Point> points, double reference_length);

  // The default for the head phantom: transparent air and brain, semi-transparent skin,
  // opaque skull (densities of make_phantom's Kak-Slaney values).
  static TransferFunction PhantomDefault();

  // colour and extinction per unit length at `density`; sigma is +infinity where the
  // opacity is 1 (compositing then treats any positive length as opaque).
  void classify(double density, glm::vec3& colour, double& sigma) const;
  // The largest extinction over [lo, hi] (0 means: nothing there is visible).
  double max_sigma(double lo, double hi) const;

  const std::vector<Point>& points() const { return points_; }
  double reference_length() const { return reference_length_; }

 private:
  double sigma_of(double opacity) const;
  std::vector<Point> points_;
  double reference_length_ = 0.1;
};

}  // namespace slf
