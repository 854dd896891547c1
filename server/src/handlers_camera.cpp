// GET /api/hardware/camera.jpg: the camera's latest frame (labd --camera URL),
// for signed-in users (watch_camera); GET /api/hardware/camera: its status.
#include "handler_util.hpp"
#include "handlers.hpp"

#include "robustlab/server/camera.hpp"

namespace rl::server {

using nlohmann::json;

Response getCameraFrame(ApiServices& svc, RouteContext& ctx) {
  if (!svc.camera) throw ApiError(404, "no_camera", "labd was started without --camera");
  auto f = svc.camera->latest();
  if (!f) {
    const json st = svc.camera->status();
    throw ApiError(503, "camera_unavailable",
                   "no frame from the camera in the last 5 s" +
                       (st["error"].is_string() ? " (" + st["error"].get<std::string>() + ")" : std::string()));
  }
  // ?after=N: 204 when frame N is still the latest (the page asks again shortly).
  if (auto it = ctx.query.find("after"); it != ctx.query.end() && it->second == std::to_string(f->seq)) {
    Response r;
    r.status = 204;
    r.contentType.clear();
    r.headers.emplace_back("X-Frame-Seq", std::to_string(f->seq));
    return r;
  }
  Response r;
  r.contentType = "image/jpeg";
  r.body = *f->jpeg;
  r.headers.emplace_back("Cache-Control", "no-store");
  r.headers.emplace_back("X-Frame-Seq", std::to_string(f->seq));
  return r;
}

Response getCameraStatus(ApiServices& svc, RouteContext&) {
  return jsonResponse(200, svc.camera ? svc.camera->status() : json{{"url", nullptr}, {"connected", false}});
}

}  // namespace rl::server
