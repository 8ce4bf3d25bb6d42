#include "schema/room_stats.h"

#include <algorithm>

#include "engine/coding.h"
#include "schema/payload_coding.h"

namespace cellar {

NeighbourFlow& RoomStats::Neighbour(uint32_t room) {
  auto it = std::lower_bound(neighbours.begin(), neighbours.end(), room,
                             [](const NeighbourFlow& f, uint32_t r) { return f.room < r; });
  if (it == neighbours.end() || it->room != room) {
    it = neighbours.insert(it, NeighbourFlow{room, 0, 0, 0});
  }
  return *it;
}

void RoomStats::Add(const RoomStats& o) {
  loads += o.loads;
  disk_loads += o.disk_loads;
  emitted_paths += o.emitted_paths;
  photons_in += o.photons_in;
  photons_out += o.photons_out;
  impacts += o.impacts;
  absorbed_paths += o.absorbed_paths;
  escaped_paths += o.escaped_paths;
  capped_paths += o.capped_paths;
  exited_paths += o.exited_paths;
  for (int c = 0; c < 3; ++c) stored_power[c] += o.stored_power[c];
  for (int i = 0; i < kBounceHistogramSize; ++i) bounce_histogram[i] += o.bounce_histogram[i];
  for (int i = 0; i < kPathHitsHistogramSize; ++i) {
    path_hits_histogram[i] += o.path_hits_histogram[i];
  }
  for (const NeighbourFlow& f : o.neighbours) {
    NeighbourFlow& mine = Neighbour(f.room);
    mine.photons_in += f.photons_in;
    mine.photons_out += f.photons_out;
  }
}

void EncodeRoomStats(const RoomStats& s, std::string* out) {
  ByteWriter w(out);
  w.U64(s.loads);
  w.U64(s.emitted_paths);
  w.U64(s.photons_in);
  w.U64(s.photons_out);
  w.U64(s.impacts);
  w.U64(s.absorbed_paths);
  w.U64(s.escaped_paths);
  w.U64(s.capped_paths);
  for (double p : s.stored_power) w.F64(p);
  w.U32(kBounceHistogramSize);
  for (uint64_t b : s.bounce_histogram) w.U64(b);
  w.U32(kPathHitsHistogramSize);
  for (uint64_t b : s.path_hits_histogram) w.U64(b);
  w.Array(s.neighbours);
  w.U64(s.disk_loads);
  w.U64(s.exited_paths);
}

Status DecodeRoomStats(ByteView payload, RoomStats* s, uint16_t version) {
  ByteReader r(payload);
  s->loads = r.U64();
  s->emitted_paths = r.U64();
  s->photons_in = r.U64();
  s->photons_out = r.U64();
  s->impacts = r.U64();
  s->absorbed_paths = r.U64();
  s->escaped_paths = r.U64();
  s->capped_paths = r.U64();
  for (double& p : s->stored_power) p = r.F64();
  if (r.U32() != kBounceHistogramSize) return Malformed("room statistics");
  for (uint64_t& b : s->bounce_histogram) b = r.U64();
  if (version >= 2) {
    if (r.U32() != kPathHitsHistogramSize) return Malformed("room statistics");
    for (uint64_t& b : s->path_hits_histogram) b = r.U64();
  }
  r.Array(&s->neighbours);
  s->disk_loads = version >= 3 ? r.U64() : s->loads;
  s->exited_paths = version >= 4 ? r.U64() : 0;
  if (!r.Done()) return Malformed("room statistics");
  return Status::OK();
}

}  // namespace cellar
