#include "modeler/find_rooms.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <map>

namespace cellar {
namespace {

constexpr double kNone = std::numeric_limits<double>::quiet_NaN();

Vec3d CrossD(Vec3d a, Vec3d b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double Len(Vec3d v) { return std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z); }

double Median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return kNone;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Vertical rays against the structure's triangles, bucketed by 0.5 m squares of the plan.
class VerticalRays {
 public:
  VerticalRays(const std::vector<Vec3d>& tris, const std::vector<FindPart>& parts) : tris_(tris) {
    lo_x_ = lo_y_ = INFINITY;
    double hi_x = -INFINITY, hi_y = -INFINITY;
    for (size_t t = 0; t < parts.size(); ++t) {
      if (parts[t] != FindPart::kStructure) continue;
      for (int k = 0; k < 3; ++k) {
        lo_x_ = std::min(lo_x_, tris[3 * t + k].x), hi_x = std::max(hi_x, tris[3 * t + k].x);
        lo_y_ = std::min(lo_y_, tris[3 * t + k].y), hi_y = std::max(hi_y, tris[3 * t + k].y);
      }
    }
    if (!(lo_x_ <= hi_x)) return;
    nx_ = int(std::floor((hi_x - lo_x_) / kBucket)) + 1;
    ny_ = int(std::floor((hi_y - lo_y_) / kBucket)) + 1;
    buckets_.resize(size_t(nx_) * size_t(ny_));
    for (size_t t = 0; t < parts.size(); ++t) {
      if (parts[t] != FindPart::kStructure) continue;
      const Vec3d* p = &tris[3 * t];
      const double nz =
          (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[1].y - p[0].y) * (p[2].x - p[0].x);
      if (std::fabs(nz) < 1e-12) continue;  // vertical: no vertical ray meets it inside
      const int x0 = Bx(std::min({p[0].x, p[1].x, p[2].x})),
                x1 = Bx(std::max({p[0].x, p[1].x, p[2].x}));
      const int y0 = By(std::min({p[0].y, p[1].y, p[2].y})),
                y1 = By(std::max({p[0].y, p[1].y, p[2].y}));
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) buckets_[size_t(y) * nx_ + x].push_back(uint32_t(t));
      }
    }
  }

  // The height of the first structure surface met going up (or down) from (x, y, z), or NaN.
  double First(double x, double y, double z, bool up) const {
    if (nx_ == 0) return kNone;
    const int bx = Bx(x), by = By(y);
    double best = kNone;
    for (uint32_t t : buckets_[size_t(by) * nx_ + bx]) {
      const Vec3d* p = &tris_[3 * size_t(t)];
      const double d =
          (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[1].y - p[0].y) * (p[2].x - p[0].x);
      const double u = ((x - p[0].x) * (p[2].y - p[0].y) - (y - p[0].y) * (p[2].x - p[0].x)) / d;
      const double v = ((p[1].x - p[0].x) * (y - p[0].y) - (p[1].y - p[0].y) * (x - p[0].x)) / d;
      if (u < 0 || v < 0 || u + v > 1) continue;
      const double h = p[0].z + u * (p[1].z - p[0].z) + v * (p[2].z - p[0].z);
      if (up ? h > z + 1e-4 && !(h >= best) : h < z - 1e-4 && !(h <= best)) best = h;
    }
    return best;
  }

 private:
  static constexpr double kBucket = 0.5;
  int Bx(double x) const { return std::clamp(int(std::floor((x - lo_x_) / kBucket)), 0, nx_ - 1); }
  int By(double y) const { return std::clamp(int(std::floor((y - lo_y_) / kBucket)), 0, ny_ - 1); }
  const std::vector<Vec3d>& tris_;
  double lo_x_ = 0, lo_y_ = 0;
  int nx_ = 0, ny_ = 0;
  std::vector<std::vector<uint32_t>> buckets_;
};

struct Level {
  double z = 0, area = 0, clear = 0;
};

// Floor levels: horizontal structure with 1.8 m or more free above it (a slab's top under a
// room, not its underside, nor a roof with nothing above), clustered within 5 cm.
std::vector<Level> FindLevels(const std::vector<Vec3d>& tris, const std::vector<FindPart>& parts,
                              const VerticalRays& rays) {
  struct Candidate {
    double z, area, free;
  };
  std::vector<Candidate> c;
  for (size_t t = 0; t < parts.size(); ++t) {
    if (parts[t] != FindPart::kStructure) continue;
    const Vec3d* p = &tris[3 * t];
    const Vec3d n = CrossD(p[1] - p[0], p[2] - p[0]);
    const double a = Len(n) / 2;
    if (!(a > 1e-4) || std::fabs(n.z) < 0.99 * 2 * a) continue;
    const double x = (p[0].x + p[1].x + p[2].x) / 3, y = (p[0].y + p[1].y + p[2].y) / 3,
                 z = (p[0].z + p[1].z + p[2].z) / 3;
    const double up = rays.First(x, y, z, true);
    if (!(up - z >= 1.8)) continue;
    c.push_back({z, a, up - z});
  }
  std::sort(c.begin(), c.end(), [](const Candidate& a, const Candidate& b) { return a.z < b.z; });
  std::vector<Level> levels;
  for (size_t i = 0; i < c.size();) {
    size_t j = i;
    double area = 0, zsum = 0;
    while (j < c.size() && c[j].z - c[i].z <= 0.05)
      area += c[j].area, zsum += c[j].z * c[j].area, ++j;
    // The clear height: the area-weighted median of the free heights above the level.
    std::vector<std::pair<double, double>> f;
    for (size_t k = i; k < j; ++k) f.emplace_back(c[k].free, c[k].area);
    std::sort(f.begin(), f.end());
    double acc = 0, clear = f.back().first;
    for (const auto& [h, a] : f) {
      acc += a;
      if (acc >= area / 2) {
        clear = h;
        break;
      }
    }
    levels.push_back({zsum / area, area, clear});
    i = j;
  }
  double largest = 0;
  for (const Level& l : levels) largest = std::max(largest, l.area);
  std::vector<Level> kept;
  for (const Level& l : levels) {
    if (l.area < std::max(2.0, 0.2 * largest)) continue;
    if (!kept.empty() && l.z - kept.back().z < 1.8) {
      if (l.area > kept.back().area) kept.back() = l;
      continue;
    }
    kept.push_back(l);
  }
  return kept;
}

struct Grid {
  double x0 = 0, y0 = 0, cell = 0.05;
  int nx = 0, ny = 0;
  size_t At(int x, int y) const { return size_t(y) * size_t(nx) + size_t(x); }
  int Cx(double x) const { return std::clamp(int(std::floor((x - x0) / cell)), 0, nx - 1); }
  int Cy(double y) const { return std::clamp(int(std::floor((y - y0) / cell)), 0, ny - 1); }
  double X(int i) const { return x0 + i * cell; }  // the cell boundary i (exact for equal i)
  double Y(int j) const { return y0 + j * cell; }
};

// The cells the structure's cut at height h passes through: a barrier no 4-connected path of free
// cells crosses (a diagonal step of the segment's walk marks a cell beside it).
std::vector<uint8_t> Cut(const std::vector<Vec3d>& tris, const std::vector<FindPart>& parts,
                         bool openings, const Grid& g, double h) {
  std::vector<uint8_t> blocked(size_t(g.nx) * g.ny, 0);
  for (size_t t = 0; t < parts.size(); ++t) {
    if (parts[t] != FindPart::kStructure && !(openings && parts[t] == FindPart::kOpening)) continue;
    const Vec3d* p = &tris[3 * t];
    const double d[3] = {p[0].z - h, p[1].z - h, p[2].z - h};
    if ((d[0] > 0 && d[1] > 0 && d[2] > 0) || (d[0] < 0 && d[1] < 0 && d[2] < 0)) continue;
    if (d[0] == 0 && d[1] == 0 && d[2] == 0) continue;  // in the cut's plane
    Vec3d q[3];
    int n = 0;
    for (int k = 0; k < 3 && n < 2; ++k) {
      const int l = (k + 1) % 3;
      if (d[k] == 0) {
        q[n++] = p[k];
      } else if ((d[k] < 0) != (d[l] < 0) && d[l] != 0) {
        const double s = d[k] / (d[k] - d[l]);
        q[n++] = p[k] + Vec3d((p[l].x - p[k].x) * s, (p[l].y - p[k].y) * s, 0);
      }
    }
    if (n == 0) continue;
    if (n == 1) q[1] = q[0];
    const double len = std::hypot(q[1].x - q[0].x, q[1].y - q[0].y);
    const int steps = int(std::ceil(len / (0.25 * g.cell))) + 1;
    int px = g.Cx(q[0].x), py = g.Cy(q[0].y);
    for (int s = 0; s <= steps; ++s) {
      const double f = double(s) / steps;
      const int x = g.Cx(q[0].x + f * (q[1].x - q[0].x)), y = g.Cy(q[0].y + f * (q[1].y - q[0].y));
      if (x != px && y != py) blocked[g.At(x, py)] = 1;
      blocked[g.At(x, y)] = 1;
      px = x, py = y;
    }
  }
  return blocked;
}

// 4-connected components of the cells where `free` is true; -1 elsewhere. Returns the count.
int Components(const Grid& g, const std::vector<uint8_t>& free, std::vector<int>* comp) {
  comp->assign(free.size(), -1);
  int n = 0;
  std::vector<size_t> stack;
  for (int y = 0; y < g.ny; ++y) {
    for (int x = 0; x < g.nx; ++x) {
      if (!free[g.At(x, y)] || (*comp)[g.At(x, y)] >= 0) continue;
      (*comp)[g.At(x, y)] = n;
      stack.assign(1, g.At(x, y));
      while (!stack.empty()) {
        const size_t c = stack.back();
        stack.pop_back();
        const int cx = int(c % g.nx), cy = int(c / g.nx);
        const int nb[4][2] = {{cx - 1, cy}, {cx + 1, cy}, {cx, cy - 1}, {cx, cy + 1}};
        for (const auto& b : nb) {
          if (b[0] < 0 || b[1] < 0 || b[0] >= g.nx || b[1] >= g.ny) continue;
          const size_t i = g.At(b[0], b[1]);
          if (free[i] && (*comp)[i] < 0) (*comp)[i] = n, stack.push_back(i);
        }
      }
      ++n;
    }
  }
  return n;
}

struct Opening {
  int a = -1, b = -1;  // storey-local rooms; b == -1: the outside
  double sill = kNone, head = kNone;
  int comp = -1;
};

std::string Fmt(const char* f, double a, double b = 0, double c = 0) {
  char s[128];
  std::snprintf(s, sizeof s, f, a, b, c);
  return s;
}

// The direction of the structure's walls, modulo a quarter turn: the peak of the area-weighted
// histogram of the vertical faces' normals (half-degree bins), refined by the mean of the
// angles within a degree of it. 0 for a plan whose walls run along the axes.
double WallDirection(const std::vector<Vec3d>& tris, const std::vector<FindPart>& parts) {
  constexpr int kBins = 180;
  constexpr double kQuarter = M_PI / 2;
  std::vector<double> weight(kBins, 0);
  std::vector<std::pair<double, double>> faces;  // (angle in [0, quarter), area)
  for (size_t t = 0; t < parts.size(); ++t) {
    if (parts[t] != FindPart::kStructure) continue;
    const Vec3d* p = &tris[3 * t];
    const Vec3d n = CrossD(p[1] - p[0], p[2] - p[0]);
    const double a = Len(n) / 2;
    if (!(a > 1e-6) || std::fabs(n.z) > 0.1 * 2 * a) continue;
    double angle = std::fmod(std::atan2(n.y, n.x) + 4 * kQuarter, kQuarter);
    if (angle >= kQuarter) angle = 0;
    faces.emplace_back(angle, a);
    weight[std::min(kBins - 1, int(angle / kQuarter * kBins))] += a;
  }
  if (faces.empty()) return 0;
  const int peak = int(std::max_element(weight.begin(), weight.end()) - weight.begin());
  const double centre = (peak + 0.5) * kQuarter / kBins;
  double sum = 0, total = 0;
  for (const auto& [angle, a] : faces) {
    // The angle's offset from the peak, taken modulo a quarter turn into (-1/8, 1/8] turn.
    double d = angle - centre;
    if (d > kQuarter / 2) d -= kQuarter;
    if (d <= -kQuarter / 2) d += kQuarter;
    if (std::fabs(d) <= M_PI / 180) sum += d * a, total += a;
  }
  double direction = centre + sum / total;
  if (direction > kQuarter / 2) direction -= kQuarter;  // the smaller turn
  // Within a hundredth of a degree the plan is taken as it is (axis-aligned walls stay exact).
  return std::fabs(direction) < 0.01 * M_PI / 180 ? 0 : direction;
}

}  // namespace

void FindRooms(const std::vector<Vec3d>& model_tris, const std::vector<FindPart>& parts,
               double cell, FoundBuilding* out) {
  *out = FoundBuilding();
  // The grid runs along the walls: the model is turned by -direction, the rooms found turned
  // back (a wall off the grid's axes would become a staircase of cells, and a portal on one a
  // staircase of small faces through which a photon can cross back at once).
  const double direction = WallDirection(model_tris, parts);
  const double turn_cos = std::cos(direction), turn_sin = std::sin(direction);
  std::vector<Vec3d> turned;
  if (direction != 0) {
    turned.reserve(model_tris.size());
    for (const Vec3d& p : model_tris)
      turned.emplace_back(turn_cos * p.x + turn_sin * p.y, -turn_sin * p.x + turn_cos * p.y, p.z);
  }
  const std::vector<Vec3d>& tris = direction != 0 ? turned : model_tris;
  const VerticalRays rays(tris, parts);
  const std::vector<Level> levels = FindLevels(tris, parts, rays);
  std::vector<bool> assigned(parts.size(), false);
  for (size_t li = 0; li < levels.size(); ++li) {
    const Level& lv = levels[li];
    const uint32_t storey = uint32_t(li);
    // The cuts, a little off round heights (a model's vertices lie on round heights).
    const double high = lv.z + std::min(0.9 * lv.clear, 2.3) + 0.0037;
    const double low = lv.z + std::min(1.1, 0.45 * lv.clear) + 0.0037;
    Grid g;
    g.cell = cell;
    double lx = INFINITY, ly = INFINITY, hx = -INFINITY, hy = -INFINITY;
    for (size_t t = 0; t < parts.size(); ++t) {
      if (parts[t] != FindPart::kStructure) continue;
      const Vec3d* p = &tris[3 * t];
      const double zl = std::min({p[0].z, p[1].z, p[2].z}), zh = std::max({p[0].z, p[1].z, p[2].z});
      if (zh < low || zl > high) continue;
      for (int k = 0; k < 3; ++k) {
        lx = std::min(lx, p[k].x), hx = std::max(hx, p[k].x);
        ly = std::min(ly, p[k].y), hy = std::max(hy, p[k].y);
      }
    }
    if (!(lx <= hx)) continue;
    // Cell boundaries half a cell off the model's extremes: the faces of a model drawn to round
    // measures lie mid-cell, not on a boundary where rounding would put them on either side.
    g.x0 = lx - 2.5 * cell, g.y0 = ly - 2.5 * cell;
    g.nx = int(std::ceil((hx - lx) / cell)) + 5, g.ny = int(std::ceil((hy - ly) / cell)) + 5;
    const std::vector<uint8_t> high_blocked = Cut(tris, parts, true, g, high);
    const std::vector<uint8_t> low_blocked = Cut(tris, parts, false, g, low);
    std::vector<uint8_t> free(high_blocked.size());
    for (size_t i = 0; i < free.size(); ++i) free[i] = !high_blocked[i];
    std::vector<int> comp;
    const int ncomp = Components(g, free, &comp);
    // Half-widths: 4-connected distance of each free cell to the nearest blocked one.
    std::vector<int> dist(free.size(), -1);
    std::deque<size_t> queue;
    for (size_t i = 0; i < free.size(); ++i) {
      if (!free[i]) dist[i] = 0, queue.push_back(i);
    }
    while (!queue.empty()) {
      const size_t c = queue.front();
      queue.pop_front();
      const int cx = int(c % g.nx), cy = int(c / g.nx);
      const int nb[4][2] = {{cx - 1, cy}, {cx + 1, cy}, {cx, cy - 1}, {cx, cy + 1}};
      for (const auto& b : nb) {
        if (b[0] < 0 || b[1] < 0 || b[0] >= g.nx || b[1] >= g.ny) continue;
        const size_t i = g.At(b[0], b[1]);
        if (dist[i] < 0) dist[i] = dist[c] + 1, queue.push_back(i);
      }
    }
    struct CompStats {
      uint64_t cells = 0;
      int widest = 0;
      bool border = false;
      int x = 0, y = 0;  // its first cell
    };
    std::vector<CompStats> cs(static_cast<size_t>(ncomp));
    for (int y = 0; y < g.ny; ++y) {
      for (int x = 0; x < g.nx; ++x) {
        const int c = comp[g.At(x, y)];
        if (c < 0) continue;
        CompStats& s = cs[size_t(c)];
        if (s.cells++ == 0) s.x = x, s.y = y;
        s.widest = std::max(s.widest, dist[g.At(x, y)]);
        s.border |= x == 0 || y == 0 || x == g.nx - 1 || y == g.ny - 1;
      }
    }
    // Regions: room k (storey-local), -1 the outside, -2 neither.
    std::vector<int> room_of_comp(size_t(ncomp), -2);
    int rooms_here = 0, narrow = 0;
    double narrow_area = 0;
    for (int c = 0; c < ncomp; ++c) {
      const CompStats& s = cs[size_t(c)];
      const double area = double(s.cells) * cell * cell;
      if (s.border) {
        room_of_comp[size_t(c)] = -1;
      } else if (s.widest * cell < 0.3 - 1e-9) {
        ++narrow, narrow_area += area;  // a wall's core, a cavity between two walls
      } else if (area < 1.0) {
        out->problems.push_back(
            "S" + std::to_string(storey) +
            Fmt(": an enclosed space of %.2f m^2 near (%.2f, %.2f)", area, g.X(s.x), g.Y(s.y)) +
            " is under 1 m^2, not a room");
      } else {
        room_of_comp[size_t(c)] = rooms_here++;
      }
    }
    std::vector<int> lab(free.size(), -2);
    for (size_t i = 0; i < lab.size(); ++i) {
      if (comp[i] >= 0) lab[i] = room_of_comp[size_t(comp[i])];
    }
    // Cells of one room touching at a corner only would give a wall edge of four faces: the
    // contact is removed (one of the two cells leaves the room).
    for (bool changed = true; changed;) {
      changed = false;
      for (int y = 0; y + 1 < g.ny; ++y) {
        for (int x = 0; x + 1 < g.nx; ++x) {
          int& a = lab[g.At(x, y)];
          int& b = lab[g.At(x + 1, y)];
          int& c = lab[g.At(x, y + 1)];
          int& d = lab[g.At(x + 1, y + 1)];
          if (a >= 0 && a == d && b != a && c != a) a = -2, changed = true;
          if (b >= 0 && b == c && a != b && d != b) b = -2, changed = true;
        }
      }
    }
    // Openings: cells open in the low cut that belong to no region.
    std::vector<uint8_t> open(free.size());
    for (size_t i = 0; i < open.size(); ++i) open[i] = !low_blocked[i] && lab[i] == -2;
    std::vector<int> ocomp;
    const int nopen = Components(g, open, &ocomp);
    std::vector<std::map<int, int>> contacts(static_cast<size_t>(nopen));
    std::vector<std::vector<size_t>> ocells(static_cast<size_t>(nopen));
    for (int y = 0; y < g.ny; ++y) {
      for (int x = 0; x < g.nx; ++x) {
        const int o = ocomp[g.At(x, y)];
        if (o < 0) continue;
        ocells[size_t(o)].push_back(g.At(x, y));
        const int nb[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
        for (const auto& b : nb) {
          if (b[0] < 0 || b[1] < 0 || b[0] >= g.nx || b[1] >= g.ny) continue;
          const int r = lab[g.At(b[0], b[1])];
          if (r >= -1) contacts[size_t(o)][r]++;
        }
      }
    }
    std::vector<Opening> openings;
    std::vector<int> opening_of_comp(size_t(nopen), -1);
    for (int o = 0; o < nopen; ++o) {
      std::vector<std::pair<int, int>> touch;  // (edges, region)
      for (const auto& [r, n] : contacts[size_t(o)]) {
        if (n * cell >= 0.3 - 1e-9) touch.emplace_back(n, r);
      }
      if (touch.size() < 2) continue;
      std::sort(touch.rbegin(), touch.rend());
      const size_t c0 = ocells[size_t(o)][0];
      const std::string near = Fmt(" near (%.2f, %.2f)", g.X(int(c0 % g.nx)), g.Y(int(c0 / g.nx)));
      if (touch.size() > 2) {
        out->problems.push_back("S" + std::to_string(storey) + ": an opening" + near + " meets " +
                                std::to_string(touch.size()) +
                                " regions, joins the two it meets most");
      }
      if (touch[0].second < 0 && touch[1].second < 0) continue;
      Opening op;
      op.a = std::max(touch[0].second, touch[1].second);
      op.b = std::min(touch[0].second, touch[1].second);
      op.comp = o;
      std::vector<double> ups, downs;
      const size_t stride = std::max<size_t>(1, ocells[size_t(o)].size() / 64);
      for (size_t k = 0; k < ocells[size_t(o)].size(); k += stride) {
        const size_t c = ocells[size_t(o)][k];
        const double x = g.X(int(c % g.nx)) + cell / 2, y = g.Y(int(c / g.nx)) + cell / 2;
        ups.push_back(rays.First(x, y, low, true));
        downs.push_back(rays.First(x, y, low, false));
      }
      op.head = Median(ups), op.sill = Median(downs);
      opening_of_comp[size_t(o)] = int(openings.size());
      openings.push_back(op);
    }
    // The rooms: floor and ceiling heights, then the shell.
    const uint32_t base = uint32_t(out->rooms.size());
    std::vector<int> xlo(size_t(rooms_here), g.nx), xhi(size_t(rooms_here), -1),
        ylo(size_t(rooms_here), g.ny), yhi(size_t(rooms_here), -1);
    std::vector<uint64_t> cells_of(size_t(rooms_here), 0);
    for (int y = 0; y < g.ny; ++y) {
      for (int x = 0; x < g.nx; ++x) {
        const int r = lab[g.At(x, y)];
        if (r < 0) continue;
        xlo[size_t(r)] = std::min(xlo[size_t(r)], x), xhi[size_t(r)] = std::max(xhi[size_t(r)], x);
        ylo[size_t(r)] = std::min(ylo[size_t(r)], y), yhi[size_t(r)] = std::max(yhi[size_t(r)], y);
        cells_of[size_t(r)]++;
      }
    }
    std::vector<double> zf(static_cast<size_t>(rooms_here)), zc(static_cast<size_t>(rooms_here));
    for (int r = 0; r < rooms_here; ++r) {
      std::vector<double> ups, downs;
      const uint64_t stride = std::max<uint64_t>(1, cells_of[size_t(r)] / 256);
      uint64_t seen = 0;
      for (int y = ylo[size_t(r)]; y <= yhi[size_t(r)]; ++y) {
        for (int x = xlo[size_t(r)]; x <= xhi[size_t(r)]; ++x) {
          if (lab[g.At(x, y)] != r || seen++ % stride) continue;
          const double cx = g.X(x) + cell / 2, cy = g.Y(y) + cell / 2;
          downs.push_back(rays.First(cx, cy, low, false));
          ups.push_back(rays.First(cx, cy, high, true));
        }
      }
      zf[size_t(r)] = Median(downs), zc[size_t(r)] = Median(ups);
      if (std::isnan(zf[size_t(r)]) || std::fabs(zf[size_t(r)] - lv.z) > 0.5) zf[size_t(r)] = lv.z;
      if (std::isnan(zc[size_t(r)])) zc[size_t(r)] = lv.z + lv.clear;
    }
    // Each opening's extent in each of its rooms; -1 where it is too low to pass.
    struct Span {
      double z0, z1;
    };
    std::vector<std::map<int, Span>> spans(
        static_cast<size_t>(rooms_here));  // room -> opening -> span
    uint32_t doors = 0, windows = 0, outer = 0;
    for (size_t oi = 0; oi < openings.size(); ++oi) {
      Opening& op = openings[oi];
      bool used = true;
      Span s[2];
      const int rs[2] = {op.a, op.b};
      for (int k = 0; k < 2; ++k) {
        const int r = rs[k] >= 0 ? rs[k] : rs[1 - k];
        double z0 = std::isnan(op.sill) ? zf[size_t(r)] : std::max(op.sill, zf[size_t(r)]);
        double z1 = std::isnan(op.head) ? zc[size_t(r)] : std::min(op.head, zc[size_t(r)]);
        if (z0 < zf[size_t(r)] + 0.05) z0 = zf[size_t(r)];
        if (z1 > zc[size_t(r)] - 0.05) z1 = zc[size_t(r)];
        s[k] = {z0, z1};
        used &= z1 - z0 >= 0.2;
      }
      if (!used) {
        op.a = -2;
        continue;
      }
      spans[size_t(op.a)][int(oi)] = s[0];
      if (op.b >= 0) {
        spans[size_t(op.b)][int(oi)] = s[1];
        ++doors;
      } else if (s[0].z0 == zf[size_t(op.a)]) {
        ++outer;
      } else {
        ++windows;
      }
    }
    std::string areas;
    for (int r = 0; r < rooms_here; ++r) {
      FoundRoom room;
      room.storey = storey;
      char name[64];
      std::snprintf(name, sizeof name, "S%u room %d", storey, r + 1);
      room.name = name;
      room.area = double(cells_of[size_t(r)]) * cell * cell;
      areas += (r ? ", " : "") + Fmt("%.1f", room.area);
      const double f = zf[size_t(r)], c = zc[size_t(r)];
      // The label of each cell seen from this room: -1 the room, an opening of it, -2 the rest.
      auto label = [&](int x, int y) {
        if (x < 0 || y < 0 || x >= g.nx || y >= g.ny) return -2;
        const size_t i = g.At(x, y);
        if (lab[i] == r) return -1;
        const int o = ocomp[i] >= 0 ? opening_of_comp[size_t(ocomp[i])] : -1;
        return o >= 0 && spans[size_t(r)].count(o) ? o : -2;
      };
      // The edge between (x-1, y) and (x, y), and between (x, y-1) and (x, y): 0 none, else
      // which side the room is and what lies across.
      auto type_v = [&](int x, int y) {
        const int a = label(x - 1, y), b = label(x, y);
        if ((a == -1) == (b == -1)) return 0;
        return a == -1 ? 2 * (b + 3) : 2 * (a + 3) + 1;
      };
      auto type_h = [&](int x, int y) {
        const int a = label(x, y - 1), b = label(x, y);
        if ((a == -1) == (b == -1)) return 0;
        return a == -1 ? 2 * (b + 3) : 2 * (a + 3) + 1;
      };
      const int x0 = xlo[size_t(r)], x1 = xhi[size_t(r)] + 1, y0 = ylo[size_t(r)],
                y1 = yhi[size_t(r)] + 1;
      std::vector<int> xs, ys;
      for (int x = x0; x <= x1; ++x) {
        bool mark = x == x0 || x == x1;
        for (int y = y0; y <= y1 && !mark; ++y) {
          mark = (y < y1 && type_v(x, y) != 0) || (x > x0 && type_h(x - 1, y) != type_h(x, y));
        }
        if (mark) xs.push_back(x);
      }
      for (int y = y0; y <= y1; ++y) {
        bool mark = y == y0 || y == y1;
        for (int x = x0; x <= x1 && !mark; ++x) {
          mark = (x < x1 && type_h(x, y) != 0) || (y > y0 && type_v(x, y - 1) != type_v(x, y));
        }
        if (mark) ys.push_back(y);
      }
      // Every wall is split at the same heights, so the vertical edges match.
      std::vector<double> zs = {f, c};
      for (const auto& [o, s] : spans[size_t(r)]) zs.push_back(s.z0), zs.push_back(s.z1);
      std::sort(zs.begin(), zs.end());
      zs.erase(std::unique(zs.begin(), zs.end()), zs.end());
      auto emit = [&](Vec3d a, Vec3d b, Vec3d cc, Vec3d d, Vec3d facing, FoundTri::Kind kind,
                      int32_t to) {
        FoundTri t1, t2;
        t1.p[0] = a, t1.p[1] = b, t1.p[2] = cc;
        t2.p[0] = a, t2.p[1] = cc, t2.p[2] = d;
        for (FoundTri* t : {&t1, &t2}) {
          const Vec3d n = CrossD(t->p[1] - t->p[0], t->p[2] - t->p[0]);
          if (n.x * facing.x + n.y * facing.y + n.z * facing.z < 0) std::swap(t->p[1], t->p[2]);
          t->kind = kind, t->to = to;
          room.shell.push_back(*t);
        }
      };
      for (size_t a = 0; a + 1 < xs.size(); ++a) {
        for (size_t b = 0; b + 1 < ys.size(); ++b) {
          if (label(xs[a], ys[b]) != -1) continue;
          const double X0 = g.X(xs[a]), X1 = g.X(xs[a + 1]), Y0 = g.Y(ys[b]), Y1 = g.Y(ys[b + 1]);
          emit({X0, Y0, f}, {X1, Y0, f}, {X1, Y1, f}, {X0, Y1, f}, {0, 0, 1},
               FoundTri::Kind::kFloor, -1);
          emit({X0, Y0, c}, {X1, Y0, c}, {X1, Y1, c}, {X0, Y1, c}, {0, 0, -1},
               FoundTri::Kind::kCeiling, -1);
        }
      }
      auto wall = [&](Vec3d p0, Vec3d p1, Vec3d facing, int partner) {
        for (size_t k = 0; k + 1 < zs.size(); ++k) {
          FoundTri::Kind kind = FoundTri::Kind::kWall;
          int32_t to = -1;
          if (partner >= 0) {
            const Span s = spans[size_t(r)].at(partner);
            if (zs[k] >= s.z0 && zs[k + 1] <= s.z1) {
              const Opening& op = openings[size_t(partner)];
              const int other = op.a == r ? op.b : op.a;
              if (other >= 0) {
                kind = FoundTri::Kind::kPortal, to = int32_t(base) + other;
              } else {
                kind = FoundTri::Kind::kWindow;
              }
            }
          }
          emit({p0.x, p0.y, zs[k]}, {p1.x, p1.y, zs[k]}, {p1.x, p1.y, zs[k + 1]},
               {p0.x, p0.y, zs[k + 1]}, facing, kind, to);
        }
      };
      // An opening is covered on the room's outline along its main direction only: where the
      // outline steps (a wall off the grid's axes), the risers across it stay wall, so that no
      // portal face lies across the passage (a photon crossing one would enter the other room
      // heading along, not through, its portal).
      std::map<int, std::pair<double, double>> run;  // opening -> (length along x, along y)
      for (int x : xs) {
        for (size_t b = 0; b + 1 < ys.size(); ++b) {
          const int t = type_v(x, ys[b]);
          if (t != 0 && t / 2 - 3 >= 0) run[t / 2 - 3].second += g.Y(ys[b + 1]) - g.Y(ys[b]);
        }
      }
      for (int y : ys) {
        for (size_t a = 0; a + 1 < xs.size(); ++a) {
          const int t = type_h(xs[a], y);
          if (t != 0 && t / 2 - 3 >= 0) run[t / 2 - 3].first += g.X(xs[a + 1]) - g.X(xs[a]);
        }
      }
      for (int x : xs) {
        for (size_t b = 0; b + 1 < ys.size(); ++b) {
          const int t = type_v(x, ys[b]);
          if (t == 0) continue;
          const bool room_west = t % 2 == 0;  // the room is the cell at x - 1
          int partner = t / 2 - 3;
          if (partner >= 0 && run[partner].second < run[partner].first) partner = -2;
          wall({g.X(x), g.Y(ys[b]), 0}, {g.X(x), g.Y(ys[b + 1]), 0}, {room_west ? -1.0 : 1.0, 0, 0},
               partner);
        }
      }
      for (int y : ys) {
        for (size_t a = 0; a + 1 < xs.size(); ++a) {
          const int t = type_h(xs[a], y);
          if (t == 0) continue;
          const bool room_south = t % 2 == 0;
          int partner = t / 2 - 3;
          if (partner >= 0 && run[partner].first <= run[partner].second) partner = -2;
          wall({g.X(xs[a]), g.Y(y), 0}, {g.X(xs[a + 1]), g.Y(y), 0},
               {0, room_south ? -1.0 : 1.0, 0}, partner);
        }
      }
      room.lo = {g.X(x0), g.Y(y0), f};
      room.hi = {g.X(x1), g.Y(y1), c};
      out->rooms.push_back(std::move(room));
    }
    // Furniture: triangles between a room's floor and ceiling, centred in the room off its walls.
    for (size_t t = 0; t < parts.size(); ++t) {
      if (assigned[t]) continue;
      const Vec3d* p = &tris[3 * t];
      const double cx = (p[0].x + p[1].x + p[2].x) / 3, cy = (p[0].y + p[1].y + p[2].y) / 3,
                   cz = (p[0].z + p[1].z + p[2].z) / 3;
      const int x = g.Cx(cx), y = g.Cy(cy);
      const int r = lab[g.At(x, y)];
      if (r < 0) continue;
      bool inside = x > 0 && y > 0 && x + 1 < g.nx && y + 1 < g.ny;
      for (int dy = -1; dy <= 1 && inside; ++dy) {
        for (int dx = -1; dx <= 1 && inside; ++dx) inside = lab[g.At(x + dx, y + dy)] == r;
      }
      const double f = zf[size_t(r)], c = zc[size_t(r)];
      if (!inside || cz <= f + 0.01 || cz >= c - 0.01) continue;
      bool within = true;
      for (int k = 0; k < 3; ++k) within &= p[k].z >= f - 0.05 && p[k].z <= c + 0.05;
      if (!within) continue;
      const Vec3d n = CrossD(p[1] - p[0], p[2] - p[0]);
      if (std::fabs(n.z) >= 0.99 * Len(n) && (cz < f + 0.05 || cz > c - 0.05)) continue;
      assigned[t] = true;
      out->rooms[base + size_t(r)].furniture.push_back(uint32_t(t));
    }
    out->doors += doors, out->windows += windows, out->outer_doors += outer;
    out->lines.push_back(
        "S" + std::to_string(storey) + Fmt(" at %.2f m, clear %.2f m: ", lv.z, lv.clear) +
        std::to_string(rooms_here) + " rooms (" + areas + " m^2), " + std::to_string(doors) +
        " doors, " + std::to_string(windows) + " windows, " + std::to_string(outer) +
        " outer doors" +
        (narrow ? "; " + std::to_string(narrow) +
                      Fmt(" enclosed spaces narrower than 0.6 m (wall cores, cavities: %.1f "
                          "m^2), not rooms",
                          narrow_area)
                : std::string()));
    out->storeys++;
  }
  if (direction == 0) return;
  for (FoundRoom& r : out->rooms) {
    r.lo = {INFINITY, INFINITY, r.lo.z};
    r.hi = {-INFINITY, -INFINITY, r.hi.z};
    for (FoundTri& t : r.shell) {
      for (Vec3d& p : t.p) {
        p = Vec3d(turn_cos * p.x - turn_sin * p.y, turn_sin * p.x + turn_cos * p.y, p.z);
        r.lo = Min(r.lo, p), r.hi = Max(r.hi, p);
      }
    }
  }
}

}  // namespace cellar
