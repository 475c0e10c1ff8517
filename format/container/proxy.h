// Where a depth proxy came from (spec/slf.md section 11, the `prxy` chunk's origin byte).
#pragma once

#include <cstdint>

namespace slf {

// Stored as one byte; values past kSceneSurface are invalid in a file.
enum class ProxyOrigin : uint8_t {
  kUnspecified = 0,
  kVisualHull = 1,           // carved from silhouettes
  kPhotoConsistentHull = 2,  // a visual hull refined by photo-consistency
  kUser = 3,                 // given by the user
  kSceneSurface = 4,         // the scene's own surface (a ray-cast source)
};
inline constexpr uint8_t kMaxProxyOrigin = uint8_t(ProxyOrigin::kSceneSurface);

inline const char* proxy_origin_name(ProxyOrigin origin) {
  switch (origin) {
    case ProxyOrigin::kUnspecified: return "unspecified";
    case ProxyOrigin::kVisualHull: return "visual hull";
    case ProxyOrigin::kPhotoConsistentHull: return "photo-consistent hull";
    case ProxyOrigin::kUser: return "user";
    case ProxyOrigin::kSceneSurface: return "scene surface";
  }
  return "?";
}

}  // namespace slf
