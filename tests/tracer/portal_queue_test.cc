#include "tracer/portal_queue.h"

#include <gtest/gtest.h>

#include <map>

namespace cellar {
namespace {

PendingPhoton Photon(uint64_t id) {
  PendingPhoton p{};
  p.path_id = id;
  return p;
}

TEST(PortalQueue, FullRowBecomesOneBlock) {
  PortalQueue q(4, 3);
  for (uint64_t i = 0; i < 7; ++i) q.Add(9, Photon(i));
  ASSERT_EQ(q.finished().size(), 2u);
  EXPECT_EQ(q.full_rows(), 2u);
  for (const PendingPhotonBlock& b : q.finished()) {
    EXPECT_EQ(b.room, 9u);
    EXPECT_EQ(b.photons.size(), 3u);
  }
  q.FlushAll();
  ASSERT_EQ(q.finished().size(), 3u);
  EXPECT_EQ(q.finished().back().photons.size(), 1u);
}

TEST(PortalQueue, EvictsLeastRecentlyUsedRow) {
  PortalQueue q(2, 100);
  q.Add(1, Photon(0));
  q.Add(2, Photon(1));
  q.Add(1, Photon(2));  // room 2 is now the least recently used
  q.Add(3, Photon(3));  // evicts room 2's row
  ASSERT_EQ(q.finished().size(), 1u);
  EXPECT_EQ(q.finished()[0].room, 2u);
  EXPECT_EQ(q.evictions(), 1u);
}

TEST(PortalQueue, KeepsEveryPhotonInOrderPerRoom) {
  PortalQueue q(3, 5);
  std::map<uint32_t, std::vector<uint64_t>> sent;
  uint64_t state = 12345;
  for (uint64_t i = 0; i < 1000; ++i) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    uint32_t room = uint32_t(state >> 60) % 7;
    q.Add(room, Photon(i));
    sent[room].push_back(i);
  }
  q.FlushAll();
  std::map<uint32_t, std::vector<uint64_t>> got;
  for (const PendingPhotonBlock& b : q.finished()) {
    EXPECT_LE(b.photons.size(), 5u);
    for (const PendingPhoton& p : b.photons) got[b.room].push_back(p.path_id);
  }
  EXPECT_EQ(got, sent);
}

}  // namespace
}  // namespace cellar
