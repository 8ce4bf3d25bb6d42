// PortalQueue: the paper's TP table, write-combining rows of photons bound for adjacent rooms.
//
// A bounded number of rows, each collecting the photons for one adjacent room. A row that fills
// up becomes one pending block (written as one record); when a photon arrives for a room that has
// no row and every row is taken, the least recently used row is evicted as a (partial) block. At
// the end of a room visit FlushAll() turns the remaining rows into blocks too: the paper keeps
// them in memory across rooms, but here the visit's commit must hold every photon it moved, or a
// crash after the commit would lose them.
//
// Thread safety: none; one queue per tracer.
#pragma once

#include <cstdint>
#include <vector>

#include "schema/pending_records.h"

namespace cellar {

struct PendingPhotonBlock {
  uint32_t room = 0;
  std::vector<PendingPhoton> photons;
};

class PortalQueue {
 public:
  // REQUIRES: rows >= 1, block_photons >= 1.
  PortalQueue(uint32_t rows, uint32_t block_photons);

  void Add(uint32_t room, const PendingPhoton& photon);
  // Moves every non-empty row to the finished blocks.
  void FlushAll();
  // Blocks ready to be written, in the order they were completed. The caller takes them.
  std::vector<PendingPhotonBlock>& finished() { return finished_; }

  uint64_t evictions() const { return evictions_; }
  uint64_t full_rows() const { return full_rows_; }

 private:
  struct Row {
    uint32_t room = 0;
    uint64_t last_used = 0;
    std::vector<PendingPhoton> photons;
  };
  void Finish(Row* row);

  uint32_t block_photons_;
  std::vector<Row> rows_;  // rows_.size() <= capacity; small, searched linearly
  uint32_t capacity_;
  uint64_t clock_ = 0;
  uint64_t evictions_ = 0, full_rows_ = 0;
  int last_row_ = -1;  // photons tend to arrive in runs for the same room
  std::vector<PendingPhotonBlock> finished_;
};

}  // namespace cellar
