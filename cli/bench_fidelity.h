// `slf bench --fidelity`: how close a conversion comes to the truth. Scenes from slf's own
// ray caster are rendered into lumigraph cubes of n x n cameras, converted with each fit and
// resampling choice, and every field is viewed on a turntable and compared with ray-cast
// views it never saw; the field sampled from the scene's exact rays at the same sphere is
// the bound a conversion can reach (spec/bench.md, "Fidelity").
#pragma once

#include <array>
#include <string>
#include <vector>

#include "format/core/progress.h"
#include "format/core/status.h"

namespace slf::cli {

struct FidelityBenchOptions {
  std::vector<std::string> scenes;  // built-in scene names; empty: all
  std::vector<int> cameras;         // cameras per cube side; empty: 4, 8, 16
  bool small = false;               // CI: 4 and 8 cameras, smaller images and fields
  // What the levels cost: the textured mesh from 8x8 cameras, depth and exact rays, at
  // these (positional, directional) levels (empty: none).
  std::vector<std::array<int, 2>> levels;
  int positional_level = 6;
  int directional_level = 4;
  int views = 36;
  int image_side = 0;               // 0: 256 (small: 128)
  int cube_pixels = 0;              // 0: 128 (small: 64)
  std::string out_dir;              // report.json / report.md; empty: print the markdown
  std::string images_dir;           // view 0: truth, plain and depth-corrected PNGs per scene
  std::string check;                // a committed report to compare PSNR with
  double psnr_tolerance = 0.3;
  int threads = 0;
  Progress::Mode progress = Progress::Mode::kAuto;
};

StatusOr<int> run_fidelity_bench(const FidelityBenchOptions& options);

}  // namespace slf::cli
