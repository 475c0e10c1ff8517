#include "viewer/view_camera.h"

namespace slf {

Status place_camera(Camera& camera, const CameraPlacement& given,
                    const std::function<StatusOr<BoundingSphere>()>& sphere) {
  if (!given.target || !(given.distance > 0) || !(given.ortho_height > 0)) {
    SLF_ASSIGN_OR_RETURN(BoundingSphere s, sphere());
    fit_view(camera, s);
  }
  if (given.target) camera.target = *given.target;
  if (given.distance > 0) camera.distance = given.distance;
  if (given.ortho_height > 0) camera.ortho_height = given.ortho_height;
  if (std::string why = camera.check(); !why.empty()) return InvalidArgument(why);
  return Status::Ok();
}

}  // namespace slf
