#include "tracer/visit_scheduler.h"

#include <gtest/gtest.h>

#include <vector>

namespace cellar {
namespace {

RoomWork Room(uint64_t decoded_bytes, uint64_t unemitted, uint64_t pending = 0,
              std::vector<uint32_t> neighbours = {}) {
  RoomWork w;
  w.decoded_bytes = decoded_bytes;
  w.unemitted_photons = unemitted;
  w.pending_photons = pending;
  w.pending_blocks = pending > 0 ? 1 : 0;
  w.largest_pending_block = pending;
  w.has_facts = true;
  w.portal_neighbours = std::move(neighbours);
  return w;
}

std::vector<int> Picks(const VisitScheduler& s, size_t k, uint32_t room = 0, uint64_t taken = 0) {
  std::vector<int> picks(k);
  s.PickRooms(room, taken, picks.data(), k);
  return picks;
}

PendingPhotonBlock Block(uint32_t room, size_t photons) {
  PendingPhotonBlock b;
  b.room = room;
  b.photons.resize(photons);
  return b;
}

TEST(VisitScheduler, PicksTheRoomWithTheMostPhotonsAmongRoomsOfOneSize) {
  VisitScheduler s({Room(1000, 10), Room(1000, 100, 20), Room(1000, 50), Room(1000, 0)}, 1 << 20);
  EXPECT_EQ(s.PickRoom(), 1);
  EXPECT_EQ(Picks(s, 4), (std::vector<int>{1, 2, 0, -1}));
  EXPECT_EQ(s.Work(1), 120u);
  EXPECT_EQ(s.RoomsWithWork(), 3u);
  EXPECT_EQ(s.UnemittedPhotons(), 160u);
}

TEST(VisitScheduler, TiesGoToTheLowestRoom) {
  VisitScheduler s({Room(500, 0), Room(500, 7), Room(500, 7), Room(500, 0, 7)}, 1 << 20);
  EXPECT_EQ(Picks(s, 3), (std::vector<int>{1, 2, 3}));
}

TEST(VisitScheduler, LeavesALargeRoomWithFewPhotonsForLater) {
  // 100 MB to decode and build for 1,000 photons waits behind a small room with fewer photons;
  // with a million photons the large room goes first.
  VisitScheduler few({Room(100'000'000, 1000), Room(100'000, 500)}, 1 << 20);
  EXPECT_EQ(Picks(few, 2), (std::vector<int>{1, 0}));
  few.ApplyVisit(1, 500, 0, {});
  EXPECT_EQ(few.PickRoom(), 0);
  VisitScheduler many({Room(100'000'000, 1'000'000), Room(100'000, 500)}, 1 << 20);
  EXPECT_EQ(Picks(many, 2), (std::vector<int>{0, 1}));
}

TEST(VisitScheduler, NoWorkNoPick) {
  VisitScheduler s({Room(100, 0), Room(100, 0)}, 1 << 20);
  EXPECT_EQ(s.PickRoom(), -1);
  EXPECT_EQ(Picks(s, 2), (std::vector<int>{-1, -1}));
  VisitScheduler none({}, 1 << 20);
  EXPECT_EQ(none.PickRoom(), -1);
}

TEST(VisitScheduler, TheGuessCountsTheVisitsPhotonsAsDone) {
  VisitScheduler s({Room(100, 100), Room(100, 50), Room(100, 20)}, 1 << 20);
  EXPECT_EQ(Picks(s, 3, 0, 100), (std::vector<int>{1, 2, -1}));
  EXPECT_EQ(Picks(s, 3, 0, 90), (std::vector<int>{1, 2, 0}));
  EXPECT_EQ(s.Work(0), 100u);  // a guess changes nothing
}

TEST(VisitScheduler, AVisitsOutcomeMovesItsWork) {
  VisitScheduler s({Room(100, 1000, 64), Room(100, 0), Room(100, 0)}, 1 << 20);
  EXPECT_EQ(s.MaxPlannedPhotons(1), 0u);
  s.ApplyVisit(0, 1000, 64, {Block(1, 300), Block(2, 5), Block(1, 2)});
  EXPECT_EQ(s.Work(0), 0u);
  EXPECT_EQ(s.pending(1), 302u);
  EXPECT_EQ(s.pending(2), 5u);
  EXPECT_EQ(s.PickRoom(), 1);
  // The largest block seen bounds what a visit may take beyond its photons.
  EXPECT_EQ(s.MaxPlannedPhotons(2), 5u + 300u);
}

TEST(VisitScheduler, AVisitIsBoundedByMaxPhotonsPerVisit) {
  VisitScheduler s({Room(100, 5000, 200)}, 1000);
  EXPECT_EQ(s.MaxVisitPhotons(), 1000u);
  EXPECT_EQ(s.VisitPhotons(0), 1000u);
  EXPECT_EQ(s.MaxPlannedPhotons(0), 1200u);
  VisitScheduler zero({Room(100, 5)}, 0);
  EXPECT_EQ(zero.VisitPhotons(0), 1u);
}

TEST(VisitScheduler, BatchPicksAreNeverAdjacent) {
  // A line of rooms 0 - 1 - 2 - 3 - 4 - 5, each with a few photons: the batch of room 0 can take
  // every other room.
  std::vector<RoomWork> rooms;
  for (uint32_t r = 0; r < 6; ++r) {
    std::vector<uint32_t> n;
    if (r > 0) n.push_back(r - 1);
    if (r < 5) n.push_back(r + 1);
    rooms.push_back(Room(1000, 10, 0, n));
  }
  VisitScheduler s(rooms, 1 << 20);
  const std::vector<uint32_t> batch = s.PickBatch(0, 64, 65536);
  EXPECT_EQ(batch, (std::vector<uint32_t>{0, 2, 4}));
  for (uint32_t a : batch) {
    for (uint32_t b : batch) EXPECT_TRUE(a == b || !s.Adjacent(a, b)) << a << " " << b;
  }
  EXPECT_TRUE(s.Adjacent(1, 0));  // one side's list is enough
  EXPECT_EQ(s.PickBatch(1, 64, 65536), (std::vector<uint32_t>{1, 3, 5}));
}

TEST(VisitScheduler, BatchKeepsToItsBounds) {
  std::vector<RoomWork> rooms;
  for (uint32_t r = 0; r < 20; ++r) rooms.push_back(Room(1000, 10));
  rooms[3].unemitted_photons = kSmallVisitPhotons;  // not small
  rooms[5].decoded_bytes = kBatchRoomBytes;         // too large beside the first
  VisitScheduler s(rooms, 1 << 20);
  const std::vector<uint32_t> all = s.PickBatch(0, 64, 1 << 20);
  EXPECT_LE(all.size(), kBatchRooms);
  for (uint32_t r : all) EXPECT_TRUE(r != 3 && r != 5) << r;
  // Room 3 is the first pick (most photons); the batch starts from the room it is given.
  EXPECT_EQ(all.front(), 0u);
  EXPECT_EQ(s.PickBatch(0, 2, 1 << 20).size(), 2u);                     // max_visits
  EXPECT_EQ(s.PickBatch(0, 64, 30), (std::vector<uint32_t>{0, 1, 2}));  // max_photons
}

TEST(VisitScheduler, NoBatchWithoutFacts) {
  std::vector<RoomWork> rooms{Room(1000, 10), Room(1000, 10), Room(1000, 10)};
  for (RoomWork& w : rooms) w.has_facts = false;
  VisitScheduler s(rooms, 1 << 20);
  EXPECT_EQ(s.PickBatch(0, 64, 65536), (std::vector<uint32_t>{0}));
  EXPECT_FALSE(s.Adjacent(0, 1));
}

TEST(VisitScheduler, RestorePutsTheCountersBack) {
  VisitScheduler s({Room(100, 10), Room(100, 0)}, 1 << 20);
  const VisitScheduler::Counters saved = s.counters();
  s.ApplyVisit(0, 10, 0, {Block(1, 4)});
  EXPECT_EQ(s.PickRoom(), 1);
  s.Restore(saved);
  EXPECT_EQ(s.PickRoom(), 0);
  EXPECT_EQ(s.pending(1), 0u);
}

}  // namespace
}  // namespace cellar
