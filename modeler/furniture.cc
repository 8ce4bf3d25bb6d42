#include "modeler/furniture.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "base/math.h"

namespace cellar {
namespace {

// A bar along local x from x0 to x1 at (y, z): handles, pipes, markers.
void AddBarX(RoomBuilder& b, const Frame& f, double x0, double x1, double y, double z, double r,
             int segments, uint16_t m) {
  b.AddFrustum(f, {x0, y, z}, {x1, y, z}, r, r, segments, m);
}

uint16_t PickFabric(const Palette& p, SplitMix64& rng) {
  const uint16_t fabrics[] = {p.fabric_blue, p.fabric_red, p.fabric_green, p.fabric_grey};
  return fabrics[rng.Below(4)];
}

// A desk of `size` with a drawer pedestal on its right: 180 triangles.
void AddDesk(RoomBuilder& b, const Frame& f, Vec3d size, const Palette& p) {
  const double w = size.x, d = size.y, h = size.z, top = 0.03;
  b.AddBox(f, {0, 0, h - top}, {w, d, h}, p.light_wood);
  b.AddBox(f, {0, 0.02, 0}, {0.03, d - 0.02, h - top}, p.light_wood);
  b.AddBox(f, {w - 0.45, 0.02, 0}, {w, d - 0.04, h - top}, p.light_wood);
  b.AddBox(f, {0.03, 0.02, 0.30}, {w - 0.45, 0.04, h - top}, p.light_wood);
  for (int i = 0; i < 3; ++i) {
    const double z0 = 0.02 + i * 0.225;
    b.AddBox(f, {w - 0.44, d - 0.04, z0}, {w - 0.01, d - 0.025, z0 + 0.215}, p.light_wood);
    AddBarX(b, f, w - 0.30, w - 0.15, d - 0.016, z0 + 0.17, 0.007, 8, p.chrome);
  }
}

void AddMonitor(RoomBuilder& b, const Frame& f, const Palette& p) {
  // Local: centred on x = 0.28, standing on z = 0; 0.56 x 0.16 x 0.51.
  b.AddBox(f, {0.17, 0.0, 0}, {0.39, 0.16, 0.015}, p.black_plastic);
  b.AddBox(f, {0.26, 0.06, 0.015}, {0.30, 0.09, 0.26}, p.black_plastic);
  b.AddBox(f, {0.0, 0.09, 0.18}, {0.56, 0.12, 0.51}, p.black_plastic);
  b.AddBox(f, {0.02, 0.12, 0.20}, {0.54, 0.125, 0.49}, p.screen);
}

// 69 keys on a base: 840 triangles. Local 0.44 x 0.14 x 0.03; the user sits at +y.
void AddKeyboard(RoomBuilder& b, const Frame& f, const Palette& p) {
  b.AddBox(f, {0, 0, 0}, {0.44, 0.14, 0.02}, p.black_plastic);
  for (int row = 0; row < 5; ++row) {
    const double y0 = 0.005 + row * 0.026;
    for (int col = 0; col < 15; ++col) {
      double x0 = 0.01 + col * 0.0285, x1 = x0 + 0.025;
      if (row == 4 && col >= 4 && col <= 10) {
        if (col != 4) continue;  // the space bar spans columns 4..10
        x1 = 0.01 + 10 * 0.0285 + 0.025;
      }
      b.AddBox(f, {x0, y0, 0.02}, {x1, y0 + 0.022, 0.03}, p.grey_plastic);
    }
  }
}

}  // namespace

void AddChair(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng) {
  const uint16_t seat = PickFabric(p, rng);
  for (double x : {0.04, 0.42}) {
    for (double y : {0.04, 0.46}) b.AddCylinder(f, {x, y, 0}, 0.018, 0.43, 12, p.wood);
  }
  b.AddBox(f, {0.01, 0.01, 0.43}, {0.45, 0.49, 0.47}, seat);
  b.AddBox(f, {0.025, 0.025, 0.47}, {0.055, 0.055, 0.90}, p.wood);
  b.AddBox(f, {0.405, 0.025, 0.47}, {0.435, 0.055, 0.90}, p.wood);
  for (double z : {0.58, 0.68, 0.80})
    b.AddBox(f, {0.055, 0.03, z}, {0.405, 0.05, z + 0.05}, p.wood);
}

void AddOfficeChair(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng) {
  const uint16_t fabric = PickFabric(p, rng);
  const Vec3d c{0.32, 0.32, 0};
  const Frame hub = f.Child(c);
  for (int k = 0; k < 5; ++k) {
    const Frame spoke = hub.Turned(2 * kPi * k / 5 + kPi / 2);
    b.AddBox(spoke, {0, -0.02, 0.06}, {0.27, 0.02, 0.10}, p.black_plastic);
    b.AddSphere(spoke, {0.26, 0, 0.03}, {0.03, 0.03, 0.03}, 8, 6, p.black_plastic);
  }
  b.AddCylinder(f, c + Vec3d{0, 0, 0.10}, 0.025, 0.35, 16, p.chrome);
  b.AddBox(f, {0.08, 0.09, 0.45}, {0.56, 0.55, 0.53}, fabric);
  b.AddBox(f, {0.29, 0.06, 0.45}, {0.35, 0.10, 0.60}, p.black_plastic);
  b.AddBox(f, {0.10, 0.06, 0.60}, {0.54, 0.12, 1.05}, fabric);
  for (double x : {0.08, 0.53}) {
    b.AddBox(f, {x, 0.25, 0.53}, {x + 0.03, 0.29, 0.70}, p.black_plastic);
    b.AddBox(f, {x - 0.02, 0.20, 0.70}, {x + 0.05, 0.46, 0.73}, p.black_plastic);
  }
}

void AddTable(RoomBuilder& b, const Frame& f, Vec3d size, uint16_t m) {
  const double w = size.x, d = size.y, h = size.z;
  b.AddBox(f, {0, 0, h - 0.03}, {w, d, h}, m);
  for (double x : {0.06, w - 0.06}) {
    for (double y : {0.06, d - 0.06}) b.AddCylinder(f, {x, y, 0}, 0.025, h - 0.03, 16, m);
  }
  b.AddBox(f, {0.05, 0.04, h - 0.12}, {w - 0.05, 0.06, h - 0.03}, m);
  b.AddBox(f, {0.05, d - 0.06, h - 0.12}, {w - 0.05, d - 0.04, h - 0.03}, m);
  b.AddBox(f, {0.04, 0.06, h - 0.12}, {0.06, d - 0.06, h - 0.03}, m);
  b.AddBox(f, {w - 0.06, 0.06, h - 0.12}, {w - 0.04, d - 0.06, h - 0.03}, m);
}

void AddSofa(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng) {
  const uint16_t fabric = rng.Chance(0.5) ? p.leather : PickFabric(p, rng);
  const double w = kSofaSize.x, d = kSofaSize.y;
  for (double x : {0.06, w - 0.06}) {
    for (double y : {0.06, d - 0.06}) b.AddCylinder(f, {x, y, 0}, 0.025, 0.08, 12, p.dark_wood);
  }
  b.AddBox(f, {0, 0, 0.08}, {w, d, 0.40}, fabric);
  b.AddBox(f, {0, 0, 0.40}, {w, 0.20, 0.80}, fabric);
  b.AddBox(f, {0, 0.20, 0.40}, {0.16, d, 0.62}, fabric);
  b.AddBox(f, {w - 0.16, 0.20, 0.40}, {w, d, 0.62}, fabric);
  for (int i = 0; i < 3; ++i) {
    const double x0 = 0.165 + i * 0.5567, x1 = x0 + 0.5467;
    b.AddBox(f, {x0, 0.21, 0.40}, {x1, d - 0.02, 0.52}, fabric);
    b.AddBox(f, {x0, 0.20, 0.52}, {x1, 0.34, 0.77}, fabric);
  }
}

void AddBench(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64&) {
  for (int i = 0; i < 3; ++i) {
    b.AddBox(f, {0, 0.15 * i, 0.42}, {kBenchSize.x, 0.15 * i + 0.12, 0.46}, p.wood);
  }
  for (double x : {0.12, kBenchSize.x - 0.12}) {
    for (double y : {0.06, 0.36}) b.AddCylinder(f, {x, y, 0}, 0.02, 0.42, 12, p.metal);
    b.AddBox(f, {x - 0.02, 0.06, 0.15}, {x + 0.02, 0.36, 0.19}, p.metal);
  }
}

void AddWorkstation(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng) {
  AddDesk(b, f.Child({0.10, 0, 0}), {1.4, 0.70, 0.74}, p);
  const double top = 0.74;
  AddMonitor(b, f.Child({0.52, 0.08, top}), p);
  AddKeyboard(b, f.Child({0.58, 0.42, top}), p);
  b.AddSphere(f, {1.16, 0.50, top + 0.012}, {0.03, 0.05, 0.018}, 10, 6, p.grey_plastic);
  AddDeskLamp(b, f.Child({0.12, 0.04, top}), p);
  b.AddCylinder(f, {1.32, 0.22, top}, 0.04, 0.10, 16, PickFabric(p, rng));
  for (int i = 0; i < 3; ++i) {
    const double dx = rng.Uniform(-0.01, 0.01), dy = rng.Uniform(-0.01, 0.01);
    b.AddBox(f, {1.18 + dx, 0.36 + dy, top + 0.004 * i},
             {1.39 + dx, 0.66 + dy, top + 0.004 * i + 0.003}, p.paper);
  }
  // The chair faces the desk (local -y of the group).
  AddOfficeChair(b, f.Child({0.80 + 0.32, 0.76 + 0.64, 0}, 2), p, rng);
}

void AddDeskLamp(RoomBuilder& b, const Frame& f, const Palette& p) {
  b.AddCylinder(f, {0.08, 0.10, 0}, 0.075, 0.02, 24, p.black_plastic);
  b.AddFrustum(f, {0.08, 0.10, 0.02}, {0.14, 0.10, 0.34}, 0.008, 0.008, 12, p.chrome);
  b.AddFrustum(f, {0.14, 0.10, 0.34}, {0.28, 0.10, 0.42}, 0.008, 0.008, 12, p.chrome);
  b.AddFrustum(f, {0.28, 0.10, 0.43}, {0.32, 0.10, 0.33}, 0.025, 0.07, 24, p.black_plastic);
}

void AddReadingTable(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng) {
  AddTable(b, f.Child({0.10, 0.55, 0}), {1.8, 1.0, 0.74}, p.wood);
  for (double x : {0.35, 1.20}) {
    AddChair(b, f.Child({x, 0, 0}), p, rng);
    AddChair(b, f.Child({x + kChairSize.x, kReadingTableSize.y, 0}, 2), p, rng);
  }
  AddDeskLamp(b, f.Child({0.20, 0.95, 0.74}), p);
  AddDeskLamp(b, f.Child({1.90, 1.15, 0.74}, 2), p);
  for (int i = 0; i < 4; ++i) {
    const double x = 0.75 + 0.18 * i + rng.Uniform(0, 0.04), y = 0.80 + rng.Uniform(0, 0.2);
    const double t = 0.02 + 0.02 * rng.Uniform();
    b.AddBox(f, {x, y, 0.74}, {x + 0.15, y + 0.22, 0.74 + t}, p.book_covers[rng.Below(8)]);
  }
}

Vec3d ConferenceTableSize(int chairs_per_side) {
  return {chairs_per_side * 0.7 + 0.4 + 2 * 0.55, 1.3 + 2 * 0.55, 0.90};
}

void AddConferenceTable(RoomBuilder& b, const Frame& f, int n, const Palette& p, SplitMix64& rng) {
  const Vec3d size = ConferenceTableSize(n);
  const double length = n * 0.7 + 0.4, x0 = 0.55, y0 = 0.55, h = 0.74;
  b.AddBox(f, {x0, y0, h - 0.04}, {x0 + length, y0 + 1.3, h}, p.dark_wood);
  for (double t : {0.25, 0.75}) {
    const double x = x0 + length * t;
    b.AddCylinder(f, {x, y0 + 0.65, 0.03}, 0.12, h - 0.07, 32, p.metal);
    b.AddBox(f, {x - 0.30, y0 + 0.30, 0}, {x + 0.30, y0 + 1.0, 0.03}, p.metal);
  }
  for (int i = 0; i < n; ++i) {
    const double x = x0 + 0.2 + 0.7 * i + 0.12;
    AddChair(b, f.Child({x, 0, 0}), p, rng);
    AddChair(b, f.Child({x + kChairSize.x, size.y, 0}, 2), p, rng);
  }
  // End chairs face along the table.
  AddChair(b, f.Child({0, size.y / 2 + kChairSize.x / 2, 0}, 3), p, rng);
  AddChair(b, f.Child({size.x, size.y / 2 - kChairSize.x / 2, 0}, 1), p, rng);
}

int BookshelfCapacity(const BookshelfSpec& s) {
  const double usable = s.width - 2 * 0.018 - 0.01;
  return s.boards * int(std::floor(usable / 0.023));
}

int BookshelfFrameTriangles(const BookshelfSpec& s) { return (4 + s.boards) * 12; }

void AddBookshelf(RoomBuilder& b, const Frame& f, const BookshelfSpec& s, const Palette& p,
                  SplitMix64& rng) {
  constexpr double kBoard = 0.018, kBack = 0.008, kPlinth = 0.08;
  const double w = s.width, d = s.depth, h = s.height;
  const uint16_t m = rng.Chance(0.5) ? p.wood : p.light_wood;
  b.AddBox(f, {0, 0, 0}, {kBoard, d, h}, m);
  b.AddBox(f, {w - kBoard, 0, 0}, {w, d, h}, m);
  b.AddBox(f, {kBoard, kBack, 0}, {w - kBoard, d, kPlinth}, m);
  b.AddBox(f, {kBoard, 0, kPlinth}, {w - kBoard, kBack, h - kBoard}, m);
  b.AddBox(f, {kBoard, kBack, h - kBoard}, {w - kBoard, d, h}, m);
  const double spacing = (h - kPlinth - kBoard) / s.boards;
  for (int k = 1; k < s.boards; ++k) {
    const double z = kPlinth + k * spacing;
    b.AddBox(f, {kBoard, kBack, z - kBoard}, {w - kBoard, d, z}, m);
  }
  const double usable = w - 2 * kBoard - 0.01, gap = 0.003;
  const double max_height = std::min(0.32, spacing - kBoard - 0.015);
  const double max_depth = std::min(0.24, d - kBack - 0.02);
  const int books = std::min(s.books, BookshelfCapacity(s));
  std::vector<double> widths;
  for (int k = 0; k < s.boards; ++k) {
    const int n = books / s.boards + (k < books % s.boards ? 1 : 0);
    widths.resize(n);
    double sum = 0;
    for (double& x : widths) sum += (x = rng.Uniform(0.02, 0.045));
    const double scale = sum + n * gap > usable ? (usable - n * gap) / sum : 1.0;
    double x = kBoard + 0.005;
    const double z = kPlinth + k * spacing;
    for (double bw : widths) {
      const double bh = rng.Uniform(0.18, max_height), bd = rng.Uniform(0.14, max_depth);
      const double x1 = x + bw * scale;
      b.AddBox(f, {x, d - 0.01 - bd, z}, {x1, d - 0.01, z + bh}, p.book_covers[rng.Below(8)]);
      x = x1 + gap;
    }
  }
}

void AddFilingCabinet(RoomBuilder& b, const Frame& f, const Palette& p) {
  b.AddBox(f, {0, 0, 0}, {0.47, 0.60, 1.32}, p.grey_plastic);
  for (int i = 0; i < 4; ++i) {
    const double z0 = 0.02 + i * 0.325;
    b.AddBox(f, {0.01, 0.60, z0}, {0.46, 0.605, z0 + 0.31}, p.grey_plastic);
    AddBarX(b, f, 0.16, 0.31, 0.612, z0 + 0.26, 0.006, 8, p.chrome);
  }
}

void AddLowCabinet(RoomBuilder& b, const Frame& f, const Palette& p) {
  b.AddBox(f, {0, 0, 0.02}, {1.2, 0.44, 0.84}, p.wood);
  b.AddBox(f, {0, 0, 0.84}, {1.2, 0.46, 0.86}, p.dark_wood);
  b.AddBox(f, {0.01, 0.44, 0.05}, {0.595, 0.45, 0.81}, p.wood);
  b.AddBox(f, {0.605, 0.44, 0.05}, {1.19, 0.45, 0.81}, p.wood);
  b.AddSphere(f, {0.55, 0.447, 0.60}, {0.012, 0.012, 0.012}, 8, 6, p.brass);
  b.AddSphere(f, {0.65, 0.447, 0.60}, {0.012, 0.012, 0.012}, 8, 6, p.brass);
}

Vec3d RadiatorSize(double width) { return {width, 0.10, 0.60}; }

void AddRadiator(RoomBuilder& b, const Frame& f, double width, const Palette& p) {
  const int fins = int(std::floor((width - 0.02) / 0.05));
  for (int i = 0; i < fins; ++i) {
    const double x = 0.02 + i * 0.05;
    b.AddBox(f, {x, 0.01, 0}, {x + 0.03, 0.09, 0.60}, p.wall_paint);
  }
  AddBarX(b, f, 0, width, 0.05, 0.05, 0.015, 12, p.wall_paint);
  AddBarX(b, f, 0, width, 0.05, 0.55, 0.015, 12, p.wall_paint);
  b.AddBox(f, {0.10, 0, 0.2}, {0.14, 0.01, 0.4}, p.metal);
  b.AddBox(f, {width - 0.14, 0, 0.2}, {width - 0.10, 0.01, 0.4}, p.metal);
}

void AddWhiteboard(RoomBuilder& b, const Frame& f, const Palette& p) {
  b.AddBox(f, {0, 0, 0}, {1.6, 0.02, 1.1}, p.metal);
  b.AddBox(f, {0.02, 0.02, 0.03}, {1.58, 0.025, 1.08}, p.whiteboard);
  b.AddBox(f, {0.3, 0.02, 0.0}, {1.3, 0.06, 0.02}, p.metal);
  const uint16_t colours[3] = {p.fabric_blue, p.signal_red, p.black_plastic};
  for (int i = 0; i < 3; ++i) {
    AddBarX(b, f, 0.4 + 0.15 * i, 0.52 + 0.15 * i, 0.042, 0.028, 0.008, 8, colours[i]);
  }
}

void AddNoticeBoard(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng) {
  b.AddBox(f, {0, 0, 0}, {1.2, 0.015, 0.8}, p.dark_wood);
  b.AddBox(f, {0.02, 0.015, 0.02}, {1.18, 0.02, 0.78}, p.cork);
  for (int i = 0; i < 16; ++i) {
    const double x = rng.Uniform(0.03, 1.17 - 0.21), z = rng.Uniform(0.03, 0.77 - 0.297);
    const double y = 0.02 + 0.0005 * (i + 1);
    b.AddBox(f, {x, y, z}, {x + 0.21, y + 0.0004, z + 0.297}, p.paper);
    b.AddSphere(f, {x + 0.105, 0.0305, z + 0.27}, {0.006, 0.006, 0.006}, 6, 4,
                i % 2 ? p.signal_red : p.fabric_blue);
  }
}

void AddMirror(RoomBuilder& b, const Frame& f, const Palette& p) {
  b.AddBox(f, {0, 0, 0}, {0.7, 0.02, 1.0}, p.dark_wood);
  b.AddBox(f, {0.04, 0.02, 0.04}, {0.66, 0.03, 0.96}, p.mirror);
}

void AddPlant(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng) {
  const Vec3d c{0.25, 0.25, 0};
  b.AddFrustum(f, c, c + Vec3d{0, 0, 0.38}, 0.15, 0.2, 24, p.terracotta);
  b.AddCylinder(f, c + Vec3d{0, 0, 0.36}, 0.185, 0.015, 24, p.soil);
  b.AddCylinder(f, c + Vec3d{0, 0, 0.37}, 0.018, 0.48, 8, p.dark_wood);
  for (int i = 0; i < 4; ++i) {
    const Vec3d centre =
        c + Vec3d{rng.Uniform(-0.06, 0.06), rng.Uniform(-0.06, 0.06), 0.85 + rng.Uniform(0, 0.2)};
    const double r = rng.Uniform(0.10, 0.16);
    b.AddSphere(f, centre, {r, r * rng.Uniform(0.8, 1.0), rng.Uniform(0.1, 0.18)}, 12, 8, p.leaf);
  }
}

void AddFloorLamp(RoomBuilder& b, const Frame& f, const Palette& p) {
  const Vec3d c{0.22, 0.22, 0};
  b.AddCylinder(f, c, 0.15, 0.03, 32, p.black_plastic);
  b.AddCylinder(f, c + Vec3d{0, 0, 0.03}, 0.012, 1.42, 12, p.chrome);
  b.AddFrustum(f, c + Vec3d{0, 0, 1.40}, c + Vec3d{0, 0, 1.70}, 0.20, 0.12, 32, p.paper);
}

void AddCoatStand(RoomBuilder& b, const Frame& f, const Palette& p) {
  const Vec3d c{0.25, 0.25, 0};
  b.AddFrustum(f, c, c + Vec3d{0, 0, 0.04}, 0.22, 0.18, 24, p.dark_wood);
  b.AddCylinder(f, c + Vec3d{0, 0, 0.04}, 0.018, 1.68, 16, p.dark_wood);
  b.AddSphere(f, c + Vec3d{0, 0, 1.74}, {0.035, 0.035, 0.035}, 10, 6, p.dark_wood);
  for (int k = 0; k < 4; ++k) {
    const double a = kPi / 2 * k;
    const Vec3d dir{std::cos(a), std::sin(a), 0};
    b.AddFrustum(f, c + Vec3d{0.018 * dir.x, 0.018 * dir.y, 1.60},
                 c + Vec3d{0.14 * dir.x, 0.14 * dir.y, 1.68}, 0.008, 0.008, 8, p.brass);
  }
}

void AddTrashBin(RoomBuilder& b, const Frame& f, const Palette& p) {
  b.AddFrustum(f, {0.15, 0.15, 0}, {0.15, 0.15, 0.36}, 0.12, 0.145, 24, p.grey_plastic);
}

void AddFireExtinguisher(RoomBuilder& b, const Frame& f, const Palette& p) {
  const Vec3d c{0.12, 0.12, 0};
  b.AddCylinder(f, c, 0.08, 0.45, 24, p.signal_red);
  b.AddSphere(f, c + Vec3d{0, 0, 0.45}, {0.08, 0.08, 0.05}, 16, 8, p.signal_red);
  b.AddCylinder(f, c + Vec3d{0, 0, 0.49}, 0.018, 0.07, 12, p.black_plastic);
  b.AddBox(f, {0.07, 0.105, 0.56}, {0.17, 0.135, 0.58}, p.black_plastic);
  b.AddFrustum(f, c + Vec3d{0.02, 0, 0.53}, c + Vec3d{0.08, 0, 0.30}, 0.008, 0.008, 8,
               p.black_plastic);
  b.AddBox(f, {0.19, 0.105, 0.24}, {0.22, 0.135, 0.30}, p.black_plastic);
}

void AddGlobe(RoomBuilder& b, const Frame& f, const Palette& p) {
  const Vec3d c{0.31, 0.31, 0};
  for (int k = 0; k < 3; ++k) {
    const double a = 2 * kPi * k / 3;
    const Vec3d dir{std::cos(a), std::sin(a), 0};
    // The legs start a little above the floor: their tilted end caps dip below their centres.
    b.AddFrustum(f, c + Vec3d{0.27 * dir.x, 0.27 * dir.y, 0.012},
                 c + Vec3d{0.05 * dir.x, 0.05 * dir.y, 0.62}, 0.012, 0.012, 12, p.dark_wood);
  }
  b.AddCylinder(f, c + Vec3d{0, 0, 0.60}, 0.03, 0.08, 12, p.dark_wood);
  const Vec3d centre = c + Vec3d{0, 0, 0.90};
  b.AddSphere(f, centre, {0.22, 0.22, 0.22}, 32, 24, p.ocean);
  // A half meridian ring in the local x-z plane, from below the globe over its top.
  constexpr int kArcSegments = 16;
  auto arc = [&](int i) {
    const double a = -kPi / 2 + kPi * i / kArcSegments;
    return centre + Vec3d{0.245 * std::cos(a), 0, 0.245 * std::sin(a)};
  };
  for (int i = 0; i < kArcSegments; ++i)
    b.AddFrustum(f, arc(i), arc(i + 1), 0.008, 0.008, 6, p.brass);
}

void AddCoffeeTable(RoomBuilder& b, const Frame& f, const Palette& p, SplitMix64& rng) {
  AddTable(b, f, kCoffeeTableSize, p.dark_wood);
  for (int i = 0; i < 3; ++i) {
    const double x = 0.1 + 0.28 * i + rng.Uniform(0, 0.05), y = 0.1 + rng.Uniform(0, 0.1);
    const double z = kCoffeeTableSize.z;
    b.AddBox(f, {x, y, z}, {x + 0.21, y + 0.28, z + 0.006}, p.book_covers[rng.Below(8)]);
  }
}

}  // namespace cellar
