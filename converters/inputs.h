// Light-field inputs other than a single .lid/.lif: lumigraph cubes described in JSON, and
// camera-grid captures (the HCI benchmark layout, Stanford gantry file names), each turned
// into a LightPack of two-plane slabs. load_input() picks the reader from the path.
// Geometry and the options for conventions the sources leave open: spec/converters.md.
#pragma once

#include <optional>
#include <string>

#include <glm/vec3.hpp>

#include "converters/lif.h"
#include "converters/lightpack.h"
#include "format/core/status.h"

namespace slf {

// ---- lumigraph cubes / slab sets in JSON --------------------------------------------------
//
// {"cube": {"centre": [0,0,0], "half_size": 1, "uv_distance": 4, "uv_half_size": 4,
//           "samples_uv": [8, 8], "samples_st": [64, 64], "format": "RGB",
//           "faces": ["+x", "-x", "+y", "-y", "+z", "-z"], "basename": "faces/{face}"},
//  "slabs": [{"id": 6, "basename": "extra", "uv": [[x,y,z,w,s,t], x4], "st": [...],
//             "samples_uv": [4, 4], "samples_st": [32, 32], "format": "RGBA"}],
//  "conventions": {"uv": "edges", "st": "pixel-centres", "rows": "top-first",
//                  "infinite_uv": "camera"},
//  "image_root": "."}
// "cube" and "slabs" may both be present. Errors name the JSON pointer of the bad field.
StatusOr<std::vector<SlabDescription>> parse_slab_json(const std::string& path, SlabConventions* conventions,
                                                       std::string* image_root);
// The slab of a cube face ("+x" ... "-z"): st = the face square, uv = the parallel square at
// `uv_distance` from the centre; a camera outside looks in with "up" = +y (+y face: -z,
// -y face: +z) and s running to its right.
SlabDescription cube_face_slab(const std::string& face, int id, const glm::dvec3& centre, double half_size,
                               double uv_distance, double uv_half_size);

// ---- camera grids -------------------------------------------------------------------------

// HCI 4D light field benchmark folder: parameters.cfg + input_CamNNN.png (row-major).
// Slab frame: the centre camera at the origin looking along -z, x right, y up, metres; the
// cameras on z = 0 (the uv plane), the st quad = the common image rectangle on the focus
// plane z = -focus_distance_m (shifted sensors make every view span it).
struct HciOptions {
  bool rows_downward = true;   // camera row 0 is the top row (+y); false: bottom row
  bool cols_rightward = true;  // camera column 0 is the leftmost (-x); false: rightmost
  double scale = 1.0;          // multiplies every length (e.g. 1000 for millimetres)
};
StatusOr<LightPack> load_hci(const std::string& folder, const HciOptions& options = {},
                             const ImageLimits& limits = {});

// Stanford gantry folder: out_RR_CC_Y_X_.png (or without the trailing underscore). The
// (X, Y) in the names are camera positions known up to scale; images are rectified onto a
// common reference plane. Cameras sit on z = 0 at (scale * X, +-scale * Y), looking along -z
// at the plane z = -plane_distance, of which each image spans plane_width x (plane_width *
// height / width) centred on the cameras' centroid.
struct GantryOptions {
  double scale = 1.0;
  bool flip_y = false;     // true: +Y in the names points down
  bool lawnmower = false;  // odd rows were shot right to left: their CC runs backwards
  std::optional<double> plane_distance;  // required
  std::optional<double> plane_width;     // required
};
StatusOr<LightPack> load_gantry(const std::string& folder, const GantryOptions& options,
                                const ImageLimits& limits = {});

// ---- any input ----------------------------------------------------------------------------

enum class InputKind { kAuto, kLid, kLif, kJson, kHci, kGantry };
const char* input_kind_name(InputKind kind);

struct InputOptions {
  InputKind kind = InputKind::kAuto;  // auto: .lid, .lif, .json by extension; folders by content
  LidLoadOptions lid;                 // also used for JSON slab sets
  LifReadOptions lif;
  HciOptions hci;
  GantryOptions gantry;
  // Overrides the conventions of every input kind (nullopt: each kind's default).
  std::optional<SlabConventions> conventions;
};

StatusOr<InputKind> detect_input(const std::string& path);
StatusOr<LightPack> load_input(const std::string& path, const InputOptions& options = {});

}  // namespace slf
