#include "tracer/portal_queue.h"

#include <algorithm>
#include <utility>

namespace cellar {

PortalQueue::PortalQueue(uint32_t rows, uint32_t block_photons)
    : block_photons_(std::max<uint32_t>(1, block_photons)), capacity_(std::max<uint32_t>(1, rows)) {
  rows_.reserve(capacity_);
}

void PortalQueue::Finish(Row* row) {
  if (row->photons.empty()) return;
  PendingPhotonBlock b;
  b.room = row->room;
  b.photons = std::move(row->photons);
  finished_.push_back(std::move(b));
  row->photons = std::vector<PendingPhoton>();
}

void PortalQueue::Add(uint32_t room, const PendingPhoton& photon) {
  ++clock_;
  int index = -1;
  if (last_row_ >= 0 && rows_[size_t(last_row_)].room == room) {
    index = last_row_;
  } else {
    for (size_t i = 0; i < rows_.size(); ++i) {
      if (rows_[i].room == room) {
        index = int(i);
        break;
      }
    }
  }
  if (index < 0) {
    if (rows_.size() < capacity_) {
      rows_.push_back(Row{room, clock_, {}});
      index = int(rows_.size() - 1);
    } else {
      auto lru = std::min_element(rows_.begin(), rows_.end(), [](const Row& a, const Row& b) {
        return a.last_used < b.last_used;
      });
      if (!lru->photons.empty()) ++evictions_;
      Finish(&*lru);
      lru->room = room;
      index = int(lru - rows_.begin());
    }
  }
  Row& row = rows_[size_t(index)];
  last_row_ = index;
  row.last_used = clock_;
  if (row.photons.capacity() == 0) row.photons.reserve(std::min<uint32_t>(block_photons_, 4096));
  row.photons.push_back(photon);
  if (row.photons.size() >= block_photons_) {
    ++full_rows_;
    Finish(&row);
  }
}

void PortalQueue::FlushAll() {
  for (Row& r : rows_) Finish(&r);
  rows_.clear();
  last_row_ = -1;
}

}  // namespace cellar
