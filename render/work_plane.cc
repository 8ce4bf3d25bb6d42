#include "render/work_plane.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace cellar {
namespace {

using FloorTriangle = RoomFloor::Triangle2;

// Whether (x, y) lies in the triangle (either winding, edges included).
bool TriangleCovers(const FloorTriangle& t, double x, double y) {
  const double d1 = (t.bx - t.ax) * (y - t.ay) - (t.by - t.ay) * (x - t.ax);
  const double d2 = (t.cx - t.bx) * (y - t.by) - (t.cy - t.by) * (x - t.bx);
  const double d3 = (t.ax - t.cx) * (y - t.cy) - (t.ay - t.cy) * (x - t.cx);
  const bool neg = d1 < 0 || d2 < 0 || d3<0, pos = d1> 0 || d2 > 0 || d3 > 0;
  return !(neg && pos);
}

// Directions of the circle a wall band is checked on.
constexpr int kBandDirections = 32;

}  // namespace

bool RoomFloor::Covers(double x, double y) const {
  return std::any_of(triangles.begin(), triangles.end(),
                     [&](const Triangle2& t) { return TriangleCovers(t, x, y); });
}

RoomFloor FloorOf(const Room& room) {
  RoomFloor f;
  // The floor level: of the horizontal surface levels (kFloorTolerance wide) in the lower half of
  // the room's height, the one whose triangles cover the most area. Not simply the lowest vertex:
  // in an imported room a furniture piece or the space's own solid can reach a few centimetres
  // below the floor (the Duplex's spaces overlap by 2 to 3 cm), and the lowest level is then a
  // sliver.
  float lowest = std::numeric_limits<float>::infinity(), highest = -lowest;
  for (const Vec3f& v : room.vertices) {
    lowest = std::min(lowest, v.z);
    highest = std::max(highest, v.z);
  }
  auto horizontal = [&](size_t i, int pass, float* z, float* len) {
    if (room.triangle_material[i] == kPortalMaterial) return false;
    const Triangle& t = room.triangles[i];
    const Vec3f a = room.vertices[t.v[0]], b = room.vertices[t.v[1]], c = room.vertices[t.v[2]];
    const Vec3f n = Cross(b - a, c - a);
    *len = Length(n);
    if (!(*len > 0)) return false;
    const float nz = n.z / *len;
    if (!(pass == 0 ? nz > 0.999f : std::fabs(nz) > 0.999f)) return false;
    *z = std::max({a.z, b.z, c.z});
    return *z <= lowest + 0.5f * (highest - lowest) + float(kFloorTolerance);
  };
  // The floor faces up into the room; a room whose floor triangles are wound the other way is
  // read with either orientation.
  for (int pass = 0; pass < 2 && f.triangles.empty(); ++pass) {
    std::vector<std::pair<float, double>> levels;  // (level's lowest z, area), few per room
    for (size_t i = 0; i < room.triangles.size(); ++i) {
      float z, len;
      if (!horizontal(i, pass, &z, &len)) continue;
      auto it = std::find_if(levels.begin(), levels.end(), [&](const auto& l) {
        return std::fabs(l.first - z) <= float(kFloorTolerance);
      });
      if (it == levels.end()) {
        levels.emplace_back(z, 0.5 * double(len));
      } else {
        it->first = std::min(it->first, z);
        it->second += 0.5 * double(len);
      }
    }
    if (levels.empty()) continue;
    const float level = std::max_element(levels.begin(), levels.end(), [](const auto& a,
                                                                           const auto& b) {
                          return a.second < b.second;
                        })->first;
    for (size_t i = 0; i < room.triangles.size(); ++i) {
      float z, len;
      if (!horizontal(i, pass, &z, &len) || std::fabs(z - level) > float(kFloorTolerance)) continue;
      const Triangle& t = room.triangles[i];
      const Vec3f a = room.vertices[t.v[0]], b = room.vertices[t.v[1]], c = room.vertices[t.v[2]];
      f.triangles.push_back({room.origin.x + a.x, room.origin.y + a.y, room.origin.x + b.x,
                             room.origin.y + b.y, room.origin.x + c.x, room.origin.y + c.y});
      f.area += 0.5 * double(len);
    }
    f.z = room.origin.z + double(level);
  }
  if (f.triangles.empty()) f.z = room.origin.z + double(lowest);
  return f;
}

Status MakeWorkPlaneGrid(const Room& room, const WorkPlaneOptions& o, WorkPlaneGrid* grid) {
  const std::string what = "room " + std::to_string(room.id) + " '" + room.name + "'";
  if (!(o.height > 0) || !std::isfinite(o.height)) {
    return Status::InvalidArgument("work-plane height must be a positive number of metres");
  }
  if (!(o.max_spacing > 0) || !std::isfinite(o.max_spacing)) {
    return Status::InvalidArgument("grid spacing must be a positive number of metres");
  }
  if (!(o.wall_band >= 0) || !std::isfinite(o.wall_band)) {
    return Status::InvalidArgument("the wall band must be a number of metres >= 0");
  }
  *grid = WorkPlaneGrid();
  const RoomFloor room_floor = FloorOf(room);
  const std::vector<FloorTriangle>& floor = room_floor.triangles;
  grid->floor_area = room_floor.area;
  if (floor.empty()) return Status::OK();
  grid->has_floor = true;
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const FloorTriangle& t : floor) {
    x0 = std::min({x0, t.ax, t.bx, t.cx});
    y0 = std::min({y0, t.ay, t.by, t.cy});
    x1 = std::max({x1, t.ax, t.bx, t.cx});
    y1 = std::max({y1, t.ay, t.by, t.cy});
  }
  const double floor_z = room_floor.z;
  grid->lo = {x0, y0, floor_z};
  grid->hi = {x1, y1, floor_z};
  grid->z = floor_z + o.height;
  // Compared as doubles before any conversion to an integer.
  const double nx = std::max(1.0, std::ceil((x1 - x0) / o.max_spacing - 1e-9));
  const double ny = std::max(1.0, std::ceil((y1 - y0) / o.max_spacing - 1e-9));
  if (!(nx * ny <= double(kMaxWorkPlanePoints))) {
    return Status::InvalidArgument(
        what + ": a grid of " + std::to_string(uint64_t(std::min(nx, 1e18))) + " x " +
        std::to_string(uint64_t(std::min(ny, 1e18))) + " cells is more than " +
        std::to_string(kMaxWorkPlanePoints) + " points; give a larger spacing");
  }
  grid->nx = uint32_t(nx);
  grid->ny = uint32_t(ny);
  grid->spacing_x = (x1 - x0) / nx;
  grid->spacing_y = (y1 - y0) / ny;
  for (uint32_t j = 0; j < grid->ny; ++j) {
    const double y = y0 + (double(j) + 0.5) * grid->spacing_y;
    for (uint32_t i = 0; i < grid->nx; ++i) {
      const double x = x0 + (double(i) + 0.5) * grid->spacing_x;
      if (!std::any_of(floor.begin(), floor.end(),
                       [&](const FloorTriangle& t) { return TriangleCovers(t, x, y); })) {
        continue;
      }
      // The band: every point at wall_band from the centre, on kBandDirections directions, must
      // lie over the floor too (whatever the triangulation, T-junctions included). Between two
      // directions a wall corner can come nearer, by wall_band (1 - cos(pi / 32)) = 0.5% of it.
      bool in_band = false;
      for (int k = 0; k < kBandDirections && o.wall_band > 0 && !in_band; ++k) {
        const double phi = 2 * 3.14159265358979323846 * double(k) / kBandDirections;
        const double px = x + o.wall_band * std::cos(phi), py = y + o.wall_band * std::sin(phi);
        in_band = !std::any_of(floor.begin(), floor.end(),
                               [&](const FloorTriangle& t) { return TriangleCovers(t, px, py); });
      }
      if (in_band) continue;
      grid->points.push_back({{x, y, grid->z}, {0, 0, 1}});
      grid->cells.push_back(j * grid->nx + i);
    }
  }
  return Status::OK();
}

IlluminanceStats SummariseIlluminance(const std::vector<double>& lux) {
  IlluminanceStats s;
  double sum = 0;
  s.min = std::numeric_limits<double>::infinity();
  s.max = -s.min;
  for (double v : lux) {
    if (std::isnan(v)) continue;
    ++s.points;
    sum += v;
    s.min = std::min(s.min, v);
    s.max = std::max(s.max, v);
  }
  if (s.points == 0) return IlluminanceStats();
  s.mean = sum / double(s.points);
  s.uniformity = s.mean > 0 ? s.min / s.mean : 0;
  return s;
}

Status ComputeRoomIlluminance(BuildingDb& db, uint32_t room, const WorkPlaneOptions& plane,
                              const ProbeOptions& probe, RoomIlluminance* out) {
  Room r;
  {
    ReadTransaction txn;
    CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&txn));
    CELLAR_RETURN_IF_ERROR(ReadRoom(txn, db.tables(), room, &r));
  }
  *out = RoomIlluminance();
  out->room = room;
  out->name = r.name;
  out->storey = r.floor;
  CELLAR_RETURN_IF_ERROR(MakeWorkPlaneGrid(r, plane, &out->grid));
  if (out->grid.points.empty()) return Status::OK();
  ProbeOptions options = probe;
  options.mark_bad_points = true;
  std::vector<ProbeResult> results;
  CELLAR_RETURN_IF_ERROR(ProbeRoom(db, room, out->grid.points, options, &results));
  out->lux.resize(results.size());
  for (size_t i = 0; i < results.size(); ++i) {
    if (results[i].problem != PointProblem::kNone) {
      out->lux[i] = std::numeric_limits<double>::quiet_NaN();
      ++out->excluded;
    } else {
      out->lux[i] = double(Illuminance(results[i].total));
    }
  }
  out->stats = SummariseIlluminance(out->lux);
  return Status::OK();
}

double PlanPixelsPerMetre(double extent) {
  return extent > 0 ? std::min(50.0, 1000.0 / extent) : 50.0;
}

void DrawIlluminancePlan(const std::vector<const RoomIlluminance*>& rooms,
                         const FalseColourScale& scale, double ppm, Rgb8Image* out) {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const RoomIlluminance* r : rooms) {
    if (!r->grid.has_floor) continue;
    x0 = std::min(x0, r->grid.lo.x);
    y0 = std::min(y0, r->grid.lo.y);
    x1 = std::max(x1, r->grid.hi.x);
    y1 = std::max(y1, r->grid.hi.y);
  }
  const int w = std::max(1, int(std::ceil((x1 - x0) * ppm)));
  const int h = std::max(1, int(std::ceil((y1 - y0) * ppm)));
  std::vector<float> values(size_t(w) * size_t(h), -std::numeric_limits<float>::infinity());
  for (const RoomIlluminance* r : rooms) {
    const WorkPlaneGrid& g = r->grid;
    for (size_t i = 0; i < g.points.size(); ++i) {
      const uint32_t ix = g.cells[i] % g.nx, iy = g.cells[i] / g.nx;
      const double cx0 = g.lo.x + double(ix) * g.spacing_x, cy0 = g.lo.y + double(iy) * g.spacing_y;
      // Pixel (px, py) covers x in [x0 + px / ppm, ...), y from y1 downwards; a pixel belongs to
      // the cell that holds its centre.
      const int px0 = int(std::lround((cx0 - x0) * ppm)),
                px1 = int(std::lround((cx0 + g.spacing_x - x0) * ppm));
      const int py0 = int(std::lround((y1 - (cy0 + g.spacing_y)) * ppm)),
                py1 = int(std::lround((y1 - cy0) * ppm));
      for (int py = std::max(0, py0); py < std::min(h, py1); ++py) {
        for (int px = std::max(0, px0); px < std::min(w, px1); ++px) {
          values[size_t(py) * size_t(w) + size_t(px)] = float(r->lux[i]);
        }
      }
    }
  }
  DrawFalseColour(values, w, h, scale, PhotometricQuantity::kIlluminance, out);
}

}  // namespace cellar
