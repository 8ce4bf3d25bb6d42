#include "tracer/visit_scheduler.h"

#include <algorithm>
#include <utility>

namespace cellar {
namespace {

// The cost model of a visit, in seconds on the 2-core development machine, from the trace
// summary's split of a trace's time (load, structure, propagation, commit). Only the ratios
// matter: the picks stayed as good with a load cost 4 times or a quarter of this one (measured
// by bench/ab-trace; docs/design-measurements.md, "What was tried and did not pay").
constexpr double kVisitSeconds = 3e-3;        // the commit
constexpr double kLoadSecondsPerByte = 6e-9;  // decoding the room and building its BVH
constexpr double kPhotonSeconds = 0.4e-6;     // tracing one photon

}  // namespace

VisitScheduler::VisitScheduler(std::vector<RoomWork> rooms, uint64_t max_photons_per_visit)
    : max_visit_photons_(std::max<uint64_t>(max_photons_per_visit, 1)) {
  const size_t n = rooms.size();
  counters_.pending.assign(n, 0);
  counters_.unemitted.assign(n, 0);
  room_bytes_.assign(n, 0);
  const bool neighbours_known =
      std::all_of(rooms.begin(), rooms.end(), [](const RoomWork& w) { return w.has_facts; });
  if (neighbours_known) neighbours_.resize(n);
  for (size_t r = 0; r < n; ++r) {
    counters_.pending[r] = rooms[r].pending_photons;
    counters_.unemitted[r] = rooms[r].unemitted_photons;
    counters_.largest_pending_block =
        std::max(counters_.largest_pending_block, rooms[r].largest_pending_block);
    room_bytes_[r] = rooms[r].decoded_bytes;
    if (neighbours_known) neighbours_[r] = std::move(rooms[r].portal_neighbours);
  }
}

int VisitScheduler::PickRoom() const {
  int pick = -1;
  PickRooms(0, 0, &pick, 1);
  return pick;
}

void VisitScheduler::PickRooms(uint32_t room, uint64_t taken, int* picks, size_t k) const {
  k = std::min(k, kMaxPicks);
  std::fill(picks, picks + k, -1);
  double rates[kMaxPicks] = {};
  for (uint32_t r = 0; r < room_count(); ++r) {
    const uint64_t w = Work(r) - (r == room ? taken : 0);
    if (w == 0) continue;
    const double cost =
        kVisitSeconds + kLoadSecondsPerByte * double(room_bytes_[r]) + kPhotonSeconds * double(w);
    const double rate = double(w) / cost;
    size_t at = k;
    while (at > 0 && (picks[at - 1] < 0 || rate > rates[at - 1])) --at;
    if (at == k) continue;
    for (size_t j = k - 1; j > at; --j) {
      picks[j] = picks[j - 1];
      rates[j] = rates[j - 1];
    }
    picks[at] = int(r);
    rates[at] = rate;
  }
}

bool VisitScheduler::Adjacent(uint32_t a, uint32_t b) const {
  if (neighbours_.empty()) return false;
  auto lists = [&](uint32_t x, uint32_t y) {
    const std::vector<uint32_t>& n = neighbours_[x];
    return std::find(n.begin(), n.end(), y) != n.end();
  };
  return lists(a, b) || lists(b, a);
}

std::vector<uint32_t> VisitScheduler::PickBatch(uint32_t first_room, uint32_t max_visits,
                                                uint64_t max_photons) const {
  std::vector<uint32_t> batch{first_room};
  if (neighbours_.empty()) return batch;
  int picks[kMaxPicks];
  PickRooms(0, 0, picks, kMaxPicks);
  uint64_t bytes = room_bytes_[first_room], photons = Work(first_room);
  const size_t most = std::min<size_t>(kBatchRooms, max_visits);
  for (int pick : picks) {
    if (pick < 0 || batch.size() >= most) break;
    const uint32_t r = uint32_t(pick);
    if (r == first_room || Work(r) >= kSmallVisitPhotons || photons + Work(r) > max_photons ||
        bytes + room_bytes_[r] > kBatchRoomBytes) {
      continue;
    }
    if (std::any_of(batch.begin(), batch.end(), [&](uint32_t b) { return Adjacent(b, r); })) {
      continue;
    }
    batch.push_back(r);
    bytes += room_bytes_[r];
    photons += Work(r);
  }
  return batch;
}

void VisitScheduler::ApplyVisit(uint32_t room, uint64_t emitted, uint64_t consumed,
                                const std::vector<PendingPhotonBlock>& sent) {
  counters_.unemitted[room] -= emitted;
  counters_.pending[room] -= consumed;
  for (const PendingPhotonBlock& b : sent) {
    counters_.pending[b.room] += b.photons.size();
    counters_.largest_pending_block =
        std::max<uint64_t>(counters_.largest_pending_block, b.photons.size());
  }
}

uint64_t VisitScheduler::UnemittedPhotons() const {
  uint64_t left = 0;
  for (uint64_t u : counters_.unemitted) left += u;
  return left;
}

uint32_t VisitScheduler::RoomsWithWork() const {
  uint32_t rooms = 0;
  for (uint32_t r = 0; r < room_count(); ++r) rooms += Work(r) > 0;
  return rooms;
}

}  // namespace cellar
