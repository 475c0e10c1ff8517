// Option checks that more than one command uses, with messages that say what is allowed.
#pragma once

#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "converters/text_tokens.h"
#include "format/container/field_description.h"
#include "format/container/mesh_chunk.h"
#include "format/core/status.h"
#include "viewer/render_backend.h"

namespace slf::cli {

// A positional sphere radius inside the bounds of spec/slf.md (CLI::Range would print them
// as "0.000000 to 1000000000000000.000000").
inline CLI::Validator radius_range() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double r = 0;
        if (!CLI::detail::lexical_cast(text, r)) return "radius '" + text + "' is not a number";
        if (r >= kMinRadius && r <= kMaxCoordinate) return {};
        return "radius " + text + " is outside [1e-15, 1e15] (the bounds of spec/slf.md)";
      },
      "RADIUS in [1e-15, 1e15]");
}

// A camera number (azimuth, elevation, distance, field of view, ortho height): finite, and > 0
// when `positive`. CLI11 parses "nan" and "inf" as doubles, and a NaN passes `<= 0` tests:
// without this a NaN distance silently meant "fit the camera".
inline CLI::Validator finite_camera_number(bool positive) {
  return CLI::Validator(
      [positive](std::string& text) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(text, v)) return "'" + text + "' is not a number";
        if (!std::isfinite(v)) return "must be finite, got " + text;
        if (positive && !(v > 0)) return "must be > 0, got " + text;
        return {};
      },
      positive ? "FINITE > 0" : "FINITE");
}

// How a command that writes a field stores its meshes (spec/slf.md sections 3 and 6):
// `--mesh-coding raw|draco` and `--omit-mesh`. The same two options on every such command.
struct MeshStorageArgs {
  std::string coding = "draco";
  bool omit = false;
  MeshEncoding encoding() const { return coding == "raw" ? MeshEncoding::kRaw : MeshEncoding::kDraco; }
};
template <typename Group>
inline void add_mesh_storage_options(Group& g, MeshStorageArgs& a, const std::string& prefix = "") {
  g.add_option("--mesh-coding", a.coding,
               prefix + "How the positional mesh and the depth proxy are stored: raw f32/u32 (readable without "
                        "Draco) or Draco (smaller)")
      ->check(CLI::IsMember({"raw", "draco"}))
      ->capture_default_str();
  g.add_flag("--omit-mesh", a.omit,
             prefix + "Leave the generated positional mesh out of the file: readers regenerate it from the base and "
                      "level (format 1.1, required feature bit 1; readers of 1.0 refuse such files)");
}

// Camera indices "U,V" (`--hold-out`, `--only`), each a whole number in 0..65535 (no slab
// has more cameras than that); repeats are dropped. The error names the option.
inline Status parse_cameras(const std::string& option, const std::vector<std::string>& texts,
                            std::vector<std::array<int, 2>>* cameras) {
  for (const std::string& text : texts) {
    std::vector<double> v;
    bool good = parse_number_list(text, &v) && v.size() == 2;
    for (size_t i = 0; good && i < 2; ++i) good = v[i] >= 0 && v[i] <= 65535 && v[i] == std::floor(v[i]);
    if (!good) return InvalidArgument(option + ": expected U,V (two camera indices >= 0), got \"" + text + "\"");
    const std::array<int, 2> c = {int(v[0]), int(v[1])};
    if (std::find(cameras->begin(), cameras->end(), c) == cameras->end()) cameras->push_back(c);
  }
  return Status::Ok();
}

// One name per idea across the commands (and the C++ and C APIs: Filter::kInterpolated,
// SLF_FILTER_INTERPOLATED). The old spellings keep working for one release, with a note.
// --filter nearest|interpolated; "linear", view's and convert's old spelling, still reads.
inline CLI::Option* add_filter_option(CLI::App& app, std::string& target, const std::string& help) {
  return app
      .add_option("--filter", target, help + "; 'linear' (the old spelling) is deprecated and is read as "
                                              "interpolated until slf 1.1")
      ->transform(CLI::Validator(
          [](std::string& text) {
            if (text == "linear") {
              std::fprintf(stderr, "slf: --filter linear is deprecated: use --filter interpolated\n");
              text = "interpolated";
            }
            return std::string();
          },
          "", "deprecated spellings"))
      ->check(CLI::IsMember({"nearest", "interpolated"}))
      ->capture_default_str();
}

// One camera default for `slf view` and `slf render-scene` (spec/viewer.md, spec/scene.md),
// so that a view and its ground truth need no camera options at all: orbit azimuth 30,
// elevation 20, fov 40, 512 x 512, and the eye placed by place_camera (viewer/view_camera.h:
// the bounding sphere fills kViewFill, 90 %, of the smaller side; view: the field's
// positional sphere, render-scene: the sphere `--slf` would sample).
struct CameraDefaults {
  static constexpr double kAzimuth = 30, kElevation = 20, kFov = 40;
  static constexpr const char* kSize = "512x512";
  // Both commands take up to OSMesa's largest frame, so every view has a truth of its size.
  static constexpr int kMaxSide = kMaxFrameSide;
};

// "WxH" (or "WXH") with 1 <= W, H <= CameraDefaults::kMaxSide.
inline StatusOr<std::pair<int, int>> parse_image_size(const std::string& text) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') || w < 1 || h < 1 ||
      w > CameraDefaults::kMaxSide || h > CameraDefaults::kMaxSide)
    return InvalidArgument("--size: expected WxH with 1 <= W, H <= " + std::to_string(CameraDefaults::kMaxSide) +
                           ", got \"" + text + "\"");
  return std::pair{w, h};
}

}  // namespace slf::cli
