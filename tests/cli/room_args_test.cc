// Rooms by number or name (cli/room_args.h), on a list of names written in the test.
#include "cli/room_args.h"

#include <gtest/gtest.h>

#include "tests/support/status_matchers.h"

namespace cellar {
namespace {

const std::vector<std::string> kNames = {"F0 stairs",    "F0 corridor A", "F0 library",
                                         "F0 office S1", "F1 office S1",  "Office",
                                         "office",       "F1 annex",      "F1 annex"};

uint32_t Resolve(const std::string& word) {
  uint32_t room = 12345;
  EXPECT_OK(ResolveRoomName(word, kNames, "--room", &room));
  return room;
}

TEST(RoomArgs, NumbersAndNames) {
  EXPECT_EQ(Resolve("0"), 0u);
  EXPECT_EQ(Resolve("2"), 2u);
  EXPECT_EQ(Resolve("F0 library"), 2u);
  EXPECT_EQ(Resolve("f0 LIBRARY"), 2u);  // no exact match: case ignored
  EXPECT_EQ(Resolve("Office"), 5u);      // an exact match wins over the case-blind ones
  EXPECT_EQ(Resolve("office"), 6u);
}

TEST(RoomArgs, UnknownNamesSuggestNearOnes) {
  uint32_t room = 7;
  Status s = ResolveRoomName("F0 libary", kNames, "--room", &room);
  EXPECT_TRUE(s.IsNotFound());
  EXPECT_NE(s.message().find("near names: 'F0 library' (2)"), std::string::npos) << s.message();
  EXPECT_EQ(room, 7u);  // left as it was
  // A part of two names: both suggested.
  s = ResolveRoomName("office s1", kNames, "--room", &room);
  EXPECT_TRUE(s.IsNotFound());
  EXPECT_NE(s.message().find("'F0 office S1' (3), 'F1 office S1' (4)"), std::string::npos)
      << s.message();
  s = ResolveRoomName("zzzzzzzzzzzzzzzz", kNames, "--room", &room);
  EXPECT_NE(s.message().find("the rooms are numbered 0 to 8"), std::string::npos) << s.message();
}

TEST(RoomArgs, RefusesBadWords) {
  uint32_t room = 0;
  EXPECT_NE(ResolveRoomName("9", kNames, "--room", &room).message().find("room 9 does not exist"),
            std::string::npos);
  EXPECT_FALSE(ResolveRoomName("99999999999999999999", kNames, "--room", &room).ok());
  EXPECT_FALSE(ResolveRoomName("", kNames, "--room", &room).ok());
  const Status shared = ResolveRoomName("F1 annex", kNames, "--room", &room);
  EXPECT_NE(shared.message().find("2 rooms have that name (numbers 7, 8)"), std::string::npos)
      << shared.message();
}

}  // namespace
}  // namespace cellar
