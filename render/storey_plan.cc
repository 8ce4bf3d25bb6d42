#include "render/storey_plan.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "render/camera.h"
#include "render/work_plane.h"

namespace cellar {
namespace {

struct StoreyRoom {
  uint32_t id = 0;
  Vec3d lo, hi;  // world box of the room's vertices
  RoomFloor floor;
};

}  // namespace

Status RenderStoreyPlan(BuildingDb& db, uint32_t storey, const RenderOptions& options, Image* image,
                        RenderSummary* summary) {
  std::vector<StoreyRoom> rooms;
  uint32_t top_storey = 0;
  {
    ReadTransaction txn;
    CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&txn));
    for (uint32_t i = 0; i < db.meta().room_count; ++i) {
      Room r;
      CELLAR_RETURN_IF_ERROR(ReadRoom(txn, db.tables(), i, &r));
      top_storey = std::max(top_storey, r.floor);
      if (r.floor != storey) continue;
      Bounds3f b;
      for (const Vec3f& v : r.vertices) b.Extend(v);
      if (b.Empty()) continue;
      rooms.push_back({i, r.origin + Vec3d(b.lo), r.origin + Vec3d(b.hi), FloorOf(r)});
    }
  }
  if (rooms.empty()) {
    return Status::NotFound("storey " + std::to_string(storey) +
                            " has no room (the building's storeys are 0 to " +
                            std::to_string(top_storey) + ")");
  }
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const StoreyRoom& r : rooms) {
    x0 = std::min(x0, r.lo.x);
    y0 = std::min(y0, r.lo.y);
    x1 = std::max(x1, r.hi.x);
    y1 = std::max(y1, r.hi.y);
  }
  const int w = options.width, h = options.height;
  // Metres a pixel, the storey's longer side (against the image's aspect) filling the image.
  const double p = std::max((x1 - x0) / double(w), (y1 - y0) / double(h));
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  image->width = w;
  image->height = h;
  image->rgb.assign(3 * size_t(w) * size_t(h), 0.0f);
  *summary = RenderSummary();
  for (const StoreyRoom& r : rooms) {
    // The pixels the room's box covers, on the image's grid.
    const int i0 = std::clamp(int(std::floor((r.lo.x - cx) / p + w / 2.0 + 1e-9)), 0, w);
    const int i1 = std::clamp(int(std::ceil((r.hi.x - cx) / p + w / 2.0 - 1e-9)), 0, w);
    const int j0 = std::clamp(int(std::floor((cy - r.hi.y) / p + h / 2.0 + 1e-9)), 0, h);
    const int j1 = std::clamp(int(std::ceil((cy - r.lo.y) / p + h / 2.0 - 1e-9)), 0, h);
    if (i1 <= i0 || j1 <= j0 || r.floor.triangles.empty()) continue;
    RenderOptions o = options;
    o.width = i1 - i0;
    o.height = j1 - j0;
    o.camera = PlanCamera(r.id, r.lo, r.hi, o.width, o.height);
    o.camera.eye.x = o.camera.target.x = cx + (0.5 * (i0 + i1) - w / 2.0) * p;
    o.camera.eye.y = o.camera.target.y = cy - (0.5 * (j0 + j1) - h / 2.0) * p;
    o.camera.ortho_height = float(double(o.height) * p);
    // The sub-image's centre lies within half a pixel of the box's: keep the eye in the room.
    o.camera.eye.x = std::clamp(o.camera.eye.x, r.lo.x, r.hi.x);
    o.camera.eye.y = std::clamp(o.camera.eye.y, r.lo.y, r.hi.y);
    o.camera.target.x = o.camera.eye.x;
    o.camera.target.y = o.camera.eye.y;
    Image part;
    RenderSummary s;
    CELLAR_RETURN_IF_ERROR(RenderImage(db, o, &part, &s));
    for (int j = j0; j < j1; ++j) {
      const double y = cy - (double(j) + 0.5 - h / 2.0) * p;
      for (int i = i0; i < i1; ++i) {
        const double x = cx + (double(i) + 0.5 - w / 2.0) * p;
        if (!r.floor.Covers(x, y)) continue;
        const size_t from = 3 * (size_t(j - j0) * size_t(o.width) + size_t(i - i0));
        const size_t to = 3 * (size_t(j) * size_t(w) + size_t(i));
        for (int k = 0; k < 3; ++k) image->rgb[to + k] = part.rgb[from + k];
      }
    }
    summary->room_visits += s.room_visits;
    summary->room_loads += s.room_loads;
    summary->rooms_touched += s.rooms_touched;
    summary->rooms_seen += s.rooms_seen;
    summary->lights_sampled += s.lights_sampled;
    summary->camera_rays += s.camera_rays;
    summary->shadow_rays += s.shadow_rays;
    summary->rays_through_portals += s.rays_through_portals;
    summary->batches += s.batches;
    summary->indirect_gathers += s.indirect_gathers;
    summary->caustic_gathers += s.caustic_gathers;
    summary->gather_rays += s.gather_rays;
    summary->neighbour_queries += s.neighbour_queries;
    summary->seconds += s.seconds;
  }
  return Status::OK();
}

}  // namespace cellar
