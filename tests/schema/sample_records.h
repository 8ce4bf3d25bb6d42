// Sample records with every field set to something other than its default, and field-by-field
// comparisons that name the field that differs. Shared by the schema tests.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "schema/meta_records.h"
#include "schema/pending_records.h"
#include "schema/photon_packing.h"
#include "schema/room.h"
#include "schema/room_stats.h"
#include "schema/trace_records.h"

namespace cellar {

inline BuildingMeta SampleMeta() {
  BuildingMeta m;
  m.units = "metres";
  m.bounds_lo = {-1.5, -2.25, 0};
  m.bounds_hi = {1e6 + 0.125, 2e6, 30.5};
  m.room_count = 12;
  m.light_count = 7;
  m.floor_count = 3;
  m.triangle_count = 123456789012ull;
  m.largest_room_triangles = 4567;
  m.largest_room = 11;
  m.uncompressed_room_bytes = 1ull << 33;
  m.compressed_room_bytes = 3ull << 30;
  m.generator = "lshape";
  m.generator_params = R"({"seed":1,"floors":2})";
  m.seed = 0xfeedfacecafebeefull;
  return m;
}

inline void ExpectMetaEq(const BuildingMeta& a, const BuildingMeta& b) {
  EXPECT_EQ(a.format_version, b.format_version);
  EXPECT_EQ(a.units, b.units);
  EXPECT_TRUE(a.bounds_lo == b.bounds_lo);
  EXPECT_TRUE(a.bounds_hi == b.bounds_hi);
  EXPECT_EQ(a.room_count, b.room_count);
  EXPECT_EQ(a.light_count, b.light_count);
  EXPECT_EQ(a.floor_count, b.floor_count);
  EXPECT_EQ(a.triangle_count, b.triangle_count);
  EXPECT_EQ(a.largest_room_triangles, b.largest_room_triangles);
  EXPECT_EQ(a.largest_room, b.largest_room);
  EXPECT_EQ(a.uncompressed_room_bytes, b.uncompressed_room_bytes);
  EXPECT_EQ(a.compressed_room_bytes, b.compressed_room_bytes);
  EXPECT_EQ(a.generator, b.generator);
  EXPECT_EQ(a.generator_params, b.generator_params);
  EXPECT_EQ(a.seed, b.seed);
}

inline Light PointLight(uint32_t id) {
  Light l;
  l.id = id;
  l.kind = LightKind::kPoint;
  l.position = {1.25f, 2.5f, 2.75f};
  l.power = {100.0f, 90.0f, 80.5f};
  return l;
}

inline Light RectLight(uint32_t id) {
  Light l;
  l.id = id;
  l.kind = LightKind::kRect;
  l.position = {0.5f, 0.5f, 2.99f};
  l.edge_u = {0.5f, 0.0f, 0.0f};
  l.edge_v = {0.0f, -0.25f, 0.0f};
  l.power = {40.0f, 40.0f, 35.0f};
  return l;
}

// A valid room: a 4 x 3 x 3 m box (12 surface triangles), a door of two portal triangles to room
// 5, an opening of one portal triangle to room 9, then one more surface triangle; three
// materials, two lights.
inline Room SampleRoom(uint32_t id = 3) {
  Room r;
  r.id = id;
  r.name = "kitchen " + std::to_string(id);
  r.floor = 1;
  r.origin = {1000.5, -2000.25, 3.0};
  r.vertices = {{0, 0, 0}, {4, 0, 0}, {4, 3, 0}, {0, 3, 0}, {0, 0, 3}, {4, 0, 3},
                {4, 3, 3}, {0, 3, 3}, {1, 0, 0}, {2, 0, 0}, {2, 0, 2}, {1, 0, 2}};
  const uint32_t faces[6][4] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  for (const auto& f : faces) {
    r.triangles.push_back({{f[0], f[1], f[2]}});
    r.triangles.push_back({{f[0], f[2], f[3]}});
  }
  for (int i = 0; i < 12; ++i) r.triangle_material.push_back(uint16_t(i < 2 ? 1 : 0));
  r.triangles.push_back({{8, 9, 10}});  // 12, 13: door to room 5
  r.triangles.push_back({{8, 10, 11}});
  r.triangles.push_back({{9, 10, 11}});  // 14: opening to room 9
  r.triangles.push_back({{0, 4, 7}});    // 15: surface again
  r.triangle_material.insert(r.triangle_material.end(),
                             {kPortalMaterial, kPortalMaterial, kPortalMaterial, 2});
  Material plaster;
  plaster.kind = MaterialKind::kDiffuse;
  plaster.albedo = {0.8f, 0.7f, 0.6f};
  plaster.name = "plaster";
  Material mirror;
  mirror.kind = MaterialKind::kMirror;
  mirror.albedo = {0.95f, 0.95f, 0.9f};
  mirror.name = "mirror";
  Material lamp;
  lamp.albedo = {0.0f, 0.0f, 0.0f};
  lamp.emission = {12.0f, 11.0f, 9.5f};
  lamp.name = "lamp panel";
  r.materials = {plaster, mirror, lamp};
  r.portals = {{5, 12, 2}, {9, 14, 1}};
  r.lights = {PointLight(4), RectLight(5)};
  return r;
}

inline void ExpectLightEq(const Light& a, const Light& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_TRUE(a.position == b.position);
  EXPECT_TRUE(a.edge_u == b.edge_u);
  EXPECT_TRUE(a.edge_v == b.edge_v);
  EXPECT_TRUE(a.power == b.power);
}

inline void ExpectRoomEq(const Room& a, const Room& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.floor, b.floor);
  EXPECT_TRUE(a.origin == b.origin);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  for (size_t i = 0; i < a.vertices.size(); ++i) EXPECT_TRUE(a.vertices[i] == b.vertices[i]) << i;
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  EXPECT_EQ(0, std::memcmp(a.triangles.data(), b.triangles.data(),
                           a.triangles.size() * sizeof(Triangle)));
  EXPECT_EQ(a.triangle_material, b.triangle_material);
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (size_t i = 0; i < a.materials.size(); ++i) {
    EXPECT_EQ(a.materials[i].kind, b.materials[i].kind) << i;
    EXPECT_TRUE(a.materials[i].albedo == b.materials[i].albedo) << i;
    EXPECT_TRUE(a.materials[i].emission == b.materials[i].emission) << i;
    EXPECT_EQ(a.materials[i].name, b.materials[i].name) << i;
  }
  ASSERT_EQ(a.portals.size(), b.portals.size());
  for (size_t i = 0; i < a.portals.size(); ++i) {
    EXPECT_EQ(a.portals[i].neighbour, b.portals[i].neighbour) << i;
    EXPECT_EQ(a.portals[i].first_triangle, b.portals[i].first_triangle) << i;
    EXPECT_EQ(a.portals[i].triangle_count, b.portals[i].triangle_count) << i;
  }
  ASSERT_EQ(a.lights.size(), b.lights.size());
  for (size_t i = 0; i < a.lights.size(); ++i) ExpectLightEq(a.lights[i], b.lights[i]);
}

inline RoomStats SampleStats() {
  RoomStats s;
  s.loads = 3;
  s.emitted_paths = 1000000;
  s.photons_in = 12345;
  s.photons_out = 2345;
  s.impacts = 3456789;
  s.absorbed_paths = 456;
  s.escaped_paths = 7;
  s.capped_paths = 89;
  s.stored_power[0] = 1.5;
  s.stored_power[1] = 2.25e10;
  s.stored_power[2] = 1e-300;
  for (int i = 0; i < kBounceHistogramSize; ++i)
    s.bounce_histogram[i] = uint64_t(1000 >> (i % 11)) + i;
  for (int i = 0; i < kPathHitsHistogramSize; ++i) s.path_hits_histogram[i] = uint64_t(7 * i + 1);
  s.Neighbour(9).photons_in = 11;
  s.Neighbour(2).photons_out = 22;
  s.Neighbour(5).photons_in = 33;
  s.Neighbour(5).photons_out = 44;
  return s;
}

inline void ExpectStatsEq(const RoomStats& a, const RoomStats& b) {
  EXPECT_EQ(a.loads, b.loads);
  EXPECT_EQ(a.emitted_paths, b.emitted_paths);
  EXPECT_EQ(a.photons_in, b.photons_in);
  EXPECT_EQ(a.photons_out, b.photons_out);
  EXPECT_EQ(a.impacts, b.impacts);
  EXPECT_EQ(a.absorbed_paths, b.absorbed_paths);
  EXPECT_EQ(a.escaped_paths, b.escaped_paths);
  EXPECT_EQ(a.capped_paths, b.capped_paths);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(a.stored_power[c], b.stored_power[c]) << c;
  for (int i = 0; i < kBounceHistogramSize; ++i) {
    EXPECT_EQ(a.bounce_histogram[i], b.bounce_histogram[i]) << i;
  }
  for (int i = 0; i < kPathHitsHistogramSize; ++i) {
    EXPECT_EQ(a.path_hits_histogram[i], b.path_hits_histogram[i]) << i;
  }
  ASSERT_EQ(a.neighbours.size(), b.neighbours.size());
  for (size_t i = 0; i < a.neighbours.size(); ++i) {
    EXPECT_EQ(a.neighbours[i].room, b.neighbours[i].room) << i;
    EXPECT_EQ(a.neighbours[i].photons_in, b.neighbours[i].photons_in) << i;
    EXPECT_EQ(a.neighbours[i].photons_out, b.neighbours[i].photons_out) << i;
  }
}

inline TraceConfig SampleTraceConfig() {
  TraceConfig c;
  c.seed = 0x123456789abcdefull;
  c.photons_per_light = 250000;
  c.max_bounces = 12;
  c.pending_block_photons = 4096;
  c.portal_rows = 64;
  c.next_sequence = 77;
  c.impact_layout = ImpactLayout::kQuantized16;
  c.impact_codec = Codec::kLz4;
  return c;
}

inline std::vector<VisibleLight> SampleVisibleLights() {
  VisibleLight a;
  a.room = 5;
  a.room_origin = {10.5, 20.25, -3.125};
  a.light = PointLight(1);
  VisibleLight b;
  b.room = 9;
  b.room_origin = {-1e5, 0.5, 6.0};
  b.light = RectLight(2);
  return {a, b, a};
}

inline View SampleView(const std::string& name = "entrance") {
  View v;
  v.name = name;
  v.room = 4;
  v.eye = {1.5, 2.5, 1.7};
  v.target = {10.0, -2.0, 1.2};
  v.up = {0.0f, 0.1f, 0.99f};
  v.vertical_fov_degrees = 47.5f;
  return v;
}

inline void ExpectViewEq(const View& a, const View& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.room, b.room);
  EXPECT_TRUE(a.eye == b.eye);
  EXPECT_TRUE(a.target == b.target);
  EXPECT_TRUE(a.up == b.up);
  EXPECT_EQ(a.vertical_fov_degrees, b.vertical_fov_degrees);
}

inline PhotonImpact SampleImpact(uint32_t i) {
  PhotonImpact p;
  std::memset(&p, 0, sizeof(p));
  p.position[0] = 0.5f + float(i);
  p.position[1] = -1.0f * float(i);
  p.position[2] = 2.0f;
  EncodeRgbe({0.1f * float(i + 1), 0.05f, 0.0f}, p.power);
  p.theta = uint8_t(i * 7);
  p.phi = uint8_t(i * 13);
  p.kd_axis = uint8_t(i % 4);
  p.bounce = uint8_t(i % 5);
  p.normal[0] = int16_t(i * 101);
  p.normal[1] = int16_t(-int(i) * 37);
  return p;
}

// A photon map node of SampleImpact(i), in a frame that holds any i below 100,000.
inline PhotonFrame SampleFrame() {
  const float lo[3] = {0, -1e5f, 0}, hi[3] = {1e5f, 0, 4};
  return FrameOverBounds(lo, hi);
}
inline PhotonNode SampleNode(uint32_t i) {
  PhotonNode n = EncodeNode(SampleFrame(), SampleImpact(i));
  n.set_kd_axis(uint8_t(i % 4));
  return n;
}

inline PendingPhoton SamplePending(uint32_t i) {
  PendingPhoton p;
  std::memset(&p, 0, sizeof(p));
  p.position[0] = 1e6 + 0.125 * i;
  p.position[1] = -2.5;
  p.position[2] = 1.0 / (i + 1);
  p.direction[0] = 0.6f;
  p.direction[1] = 0.8f;
  p.direction[2] = 0.0f;
  p.power[0] = 1.0f + float(i);
  p.power[1] = 2.0f;
  p.power[2] = 3.0f;
  p.path_id = MakePathId(i % 3, i * 1000);
  p.bounce = uint16_t(i % 4);
  p.flags = i % 2 ? kPendingPrimary : 0;
  p.from_room = 40 + i;
  return p;
}

inline QueuedRay SampleRay(uint32_t i) {
  QueuedRay r;
  std::memset(&r, 0, sizeof(r));
  r.origin[0] = 0.25 * i;
  r.origin[1] = 1e7;
  r.origin[2] = -0.5;
  r.direction[2] = 1.0f;
  r.weight[0] = r.weight[1] = r.weight[2] = 0.5f;
  r.pixel = 640 * i + 3;
  r.t_max = float(i) + 0.5f;
  r.kind = uint16_t(i % 2 ? RayKind::kShadow : RayKind::kCamera);
  r.depth = uint16_t(i % 7);
  r.from_room = i;
  return r;
}

template <typename T>
bool SameBytes(const T* a, const T* b, size_t n) {
  return n == 0 || std::memcmp(a, b, n * sizeof(T)) == 0;
}

}  // namespace cellar
