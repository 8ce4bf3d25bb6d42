// VisitScheduler: which room the tracer visits next, and which small visits are traced together.
//
// It knows, per room, the photons its lights have still to emit, the photons waiting in its
// pending blocks, its decoded size and its portal neighbours: it starts from the database's
// RoomWork (schema/room_work.h) and learns only the outcome of each visit (ApplyVisit: photons
// emitted and consumed, blocks sent to neighbours), which is what the visit commits. So its picks
// are a function of the durable state, by construction: a resumed run makes the picks an
// uninterrupted one makes.
//
// The pick is the room whose visit moves the most photons per second of modelled cost: a fixed
// cost per visit (its commit), a load cost in proportion to the room's decoded size (decoding,
// building its BVH) and a cost per photon. This is the paper's most-work-first (Section 5.2),
// with large rooms that hold a few photons left until their neighbours have sent them more.
//
// Thread safety: none for ApplyVisit and Restore; the const methods may run on several threads at
// once. Internal to tracer/.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "schema/room_work.h"
#include "tracer/portal_queue.h"

namespace cellar {

// The picks a caller may ask for at once (PickRooms), and among which a batch is chosen.
inline constexpr size_t kMaxPicks = 16;
// A visit of fewer photons than this costs less to trace than its commit (kVisitSeconds in
// visit_scheduler.cc): such visits, which make most of a trace's tail, share one write
// transaction, and those of rooms that share no portal are traced together (PickBatch).
inline constexpr uint64_t kSmallVisitPhotons = 4096;
// A batch holds at most kBatchRooms rooms and kBatchRoomBytes of decoded rooms (its rooms and
// their structures are in memory together): more rooms keep more cores busy in the tail, for
// more memory. Measured by bench/ab-trace on Tower and Octagon (docs/results.md).
inline constexpr size_t kBatchRooms = 16;
inline constexpr uint64_t kBatchRoomBytes = uint64_t(16) << 20;

class VisitScheduler {
 public:
  // The counters that visits change, to put back when a group of visits is run again.
  struct Counters {
    std::vector<uint64_t> pending;    // photons waiting in pending blocks, per room
    std::vector<uint64_t> unemitted;  // photons the room's lights have still to emit
    uint64_t largest_pending_block = 0;
  };

  VisitScheduler() = default;
  // `rooms` is the building's work, indexed by room id (ScanRoomWork); the neighbours are known
  // when every room has facts. A visit traces at most `max_photons_per_visit` photons (0 counts
  // as 1).
  VisitScheduler(std::vector<RoomWork> rooms, uint64_t max_photons_per_visit);

  uint32_t room_count() const { return uint32_t(counters_.pending.size()); }
  uint64_t pending(uint32_t room) const { return counters_.pending[room]; }
  uint64_t unemitted(uint32_t room) const { return counters_.unemitted[room]; }
  // Photons left in `room`: unemitted and pending.
  uint64_t Work(uint32_t room) const { return pending(room) + unemitted(room); }
  uint64_t MaxVisitPhotons() const { return max_visit_photons_; }
  // The photons a visit of `room` would trace now.
  uint64_t VisitPhotons(uint32_t room) const { return std::min(Work(room), max_visit_photons_); }
  // At least the photons a visit of `room` will take, known before reading anything: a visit
  // takes whole pending blocks, so the last one may pass VisitPhotons by less than a block.
  uint64_t MaxPlannedPhotons(uint32_t room) const {
    return VisitPhotons(room) + (pending(room) > 0 ? counters_.largest_pending_block : 0);
  }

  // The room to visit next, or -1 when no work is left.
  int PickRoom() const;
  // The next `k` picks (at most kMaxPicks), best first, into picks[0..k) (-1 past the rooms with
  // work), with `taken` photons of `room`'s work counted as done and as if no visit sent photons
  // to the others: the guess, made while a visit of `room` is under way, of the visits after it.
  // Of equal rates the lowest room comes first.
  void PickRooms(uint32_t room, uint64_t taken, int* picks, size_t k) const;
  // `first_room` (the pick) and the small visits that may share its batch: among the next
  // kMaxPicks picks, rooms of fewer than kSmallVisitPhotons photons with no portal to a room
  // already in it, within kBatchRooms, kBatchRoomBytes, `max_visits` and `max_photons`. Only
  // `first_room` when the neighbours are unknown (a database without facts records).
  std::vector<uint32_t> PickBatch(uint32_t first_room, uint32_t max_visits,
                                  uint64_t max_photons) const;
  // Rooms that share a portal (false when the neighbours are unknown).
  bool Adjacent(uint32_t a, uint32_t b) const;

  // A visit of `room` emitted `emitted` photons, consumed `consumed` pending photons and sent
  // `sent` to its neighbours. REQUIRES: emitted <= unemitted(room), consumed <= pending(room).
  void ApplyVisit(uint32_t room, uint64_t emitted, uint64_t consumed,
                  const std::vector<PendingPhotonBlock>& sent);

  const Counters& counters() const { return counters_; }
  void Restore(const Counters& counters) { counters_ = counters; }
  // Photons the lights have still to emit, in every room; rooms with any work.
  uint64_t UnemittedPhotons() const;
  uint32_t RoomsWithWork() const;

 private:
  Counters counters_;
  std::vector<uint64_t> room_bytes_;  // decoded size of each room record (the cost of a load)
  std::vector<std::vector<uint32_t>> neighbours_;  // per room, through its portals; empty: unknown
  uint64_t max_visit_photons_ = 1;
};

}  // namespace cellar
