#include "tracer/visit_records.h"

#include <algorithm>
#include <string>

namespace cellar {
namespace {

// Impacts per impact record: 1.5 MB, well inside LMDB's overflow pages (8-byte aligned).
constexpr size_t kImpactBlockPhotons = 65536;

}  // namespace

Status CheckEmissionProgress(uint32_t id, const EmissionProgress& progress, const Room& room) {
  if (progress.emitted.size() != room.lights.size()) {
    return Status::Corruption("run key emit/" + std::to_string(id) + ": emission progress for " +
                              std::to_string(progress.emitted.size()) + " lights, room has " +
                              std::to_string(room.lights.size()));
  }
  return Status::OK();
}

Status PlanVisit(const Transaction& txn, const BuildingTables& t, uint32_t photons_per_light,
                 uint64_t max_photons_per_visit, uint32_t id, VisitPlan* plan) {
  CELLAR_RETURN_IF_ERROR(ReadEmissionProgress(txn, t, id, &plan->progress));
  CELLAR_RETURN_IF_ERROR(ReadLightVisibility(txn, t, id, &plan->visible));
  // This visit's photons, bounded by max_photons_per_visit: lights first, then pending blocks in
  // key order.
  uint64_t budget = std::max<uint64_t>(max_photons_per_visit, 1);
  EmissionProgress& progress = plan->progress;
  for (uint32_t l = 0; l < progress.emitted.size() && budget > 0; ++l) {
    uint32_t done = progress.emitted[l];
    uint32_t take = uint32_t(std::min<uint64_t>(photons_per_light - done, budget));
    for (uint32_t first = done; first < done + take; first += kChunkPhotons) {
      uint32_t n = std::min(kChunkPhotons, done + take - first);
      plan->chunks.push_back(WorkChunk{true, l, first, n, nullptr, 0});
    }
    progress.emitted[l] = done + take;
    budget -= take;
    plan->emitted_now += take;
  }
  if (budget == 0) return Status::OK();
  return ForEachPendingBlock(
      txn, t, id, &plan->misaligned,
      [&](uint64_t seq, MappedArray<PendingPhoton> block, bool* stop) -> Status {
        plan->consumed_seqs.push_back(seq);
        for (size_t first = 0; first < block.size(); first += kChunkPhotons) {
          size_t n = std::min<size_t>(kChunkPhotons, block.size() - first);
          plan->chunks.push_back(WorkChunk{false, 0, 0, 0, block.data() + first, n});
        }
        for (const PendingPhoton& p : block) plan->delta.Neighbour(p.from_room).photons_in++;
        plan->consumed_photons += block.size();
        budget -= std::min<uint64_t>(budget, block.size());
        *stop = budget == 0;
        return Status::OK();
      });
}

PhotonFrame RoomImpactFrameOf(const Room& room) {
  Bounds3f bounds;
  for (const Vec3f& v : room.vertices) bounds.Extend(v);
  return RoomImpactFrame(bounds);
}

VisitWrite MergeVisit(uint32_t id, const Room& room, VisitPlan&& plan,
                      const std::vector<ChunkResult>& results, bool from_disk, PortalQueue* queue,
                      uint64_t* caustic_impacts) {
  RoomStats delta = std::move(plan.delta);
  delta.loads = 1;
  delta.disk_loads = from_disk ? 1 : 0;
  uint64_t visit_impacts = 0;
  std::vector<std::pair<uint32_t, uint32_t>> new_visibility;  // (neighbour, light id)
  for (size_t i = 0; i < plan.chunks.size(); ++i) {
    const ChunkResult& r = results[i];
    const ChunkCounters& c = r.counters;
    delta.emitted_paths += c.emitted;
    delta.photons_in += c.entered;
    delta.photons_out += c.portal_out;
    delta.impacts += c.impacts;
    *caustic_impacts += c.caustic_impacts;
    delta.absorbed_paths += c.absorbed;
    delta.escaped_paths += c.escaped;
    delta.capped_paths += c.capped;
    delta.exited_paths += c.exited;
    for (int k = 0; k < 3; ++k) delta.stored_power[k] += c.stored_power[k];
    for (int k = 0; k < kPathHitsHistogramSize; ++k) {
      delta.path_hits_histogram[k] += c.path_hits_histogram[k];
    }
    for (int k = 0; k < kBounceHistogramSize; ++k)
      delta.bounce_histogram[k] += c.bounce_histogram[k];
    visit_impacts += r.impacts.size();
    for (const OutgoingPhoton& o : r.outgoing) {
      queue->Add(o.to_room, o.photon);
      delta.Neighbour(o.to_room).photons_out++;
      if (o.photon.flags & kPendingPrimary) new_visibility.emplace_back(o.to_room, o.light_id);
    }
  }
  queue->FlushAll();
  std::sort(new_visibility.begin(), new_visibility.end());
  new_visibility.erase(std::unique(new_visibility.begin(), new_visibility.end()),
                       new_visibility.end());

  // The lights of this room or of rooms seen through it, as records for the neighbours.
  auto find_light = [&](uint32_t light_id, VisibleLight* out) {
    for (const Light& l : room.lights) {
      if (l.id == light_id) {
        *out = VisibleLight{id, room.origin, l};
        return true;
      }
    }
    for (const VisibleLight& v : plan.visible) {
      if (v.light.id == light_id) {
        *out = v;
        return true;
      }
    }
    return false;
  };

  VisitWrite w;
  w.room = id;
  w.photons = plan.photons();
  w.emitted = plan.emitted_now;
  w.consumed = plan.consumed_photons;
  w.consumed_seqs = std::move(plan.consumed_seqs);
  w.chunk_count = plan.chunks.size();
  w.impacts = visit_impacts;
  w.blocks = std::move(queue->finished());
  queue->finished().clear();
  w.delta = std::move(delta);
  w.write_progress = !room.lights.empty();
  w.progress = std::move(plan.progress);
  for (const auto& [neighbour, light_id] : new_visibility) {
    VisibleLight v;
    if (find_light(light_id, &v)) w.visibility.emplace_back(neighbour, v);
  }
  return w;
}

Status WriteVisit(WriteTransaction& txn, const BuildingTables& t, const ImpactBlockCoding& coding,
                  const VisitWrite& w, std::vector<PhotonImpact>* staged) {
  const uint32_t id = w.room;
  for (uint64_t seq : w.consumed_seqs) {
    CELLAR_RETURN_IF_ERROR(DeletePendingBlock(txn, t, id, seq));
  }
  // The impacts go out in blocks of kImpactBlockPhotons, the chunks' impacts concatenated in
  // chunk order, staged one block at a time.
  uint64_t seq;
  CELLAR_RETURN_IF_ERROR(NextBlockSequence(txn, t.impacts, id, &seq));
  staged->clear();
  staged->reserve(std::min<uint64_t>(kImpactBlockPhotons, w.impacts));
  for (size_t i = 0; i < w.chunk_count; ++i) {
    const std::vector<PhotonImpact>& impacts = (*w.results)[i].impacts;
    for (size_t first = 0; first < impacts.size();) {
      const size_t n = std::min(impacts.size() - first, kImpactBlockPhotons - staged->size());
      staged->insert(staged->end(), impacts.begin() + ptrdiff_t(first),
                     impacts.begin() + ptrdiff_t(first + n));
      first += n;
      if (staged->size() == kImpactBlockPhotons) {
        CELLAR_RETURN_IF_ERROR(
            WriteImpactBlock(txn, t, id, seq++, staged->data(), staged->size(), coding,
                             &w.impact_frame));
        staged->clear();
      }
    }
  }
  if (!staged->empty()) {
    CELLAR_RETURN_IF_ERROR(
        WriteImpactBlock(txn, t, id, seq++, staged->data(), staged->size(), coding,
                         &w.impact_frame));
  }
  // Maps a preview built from the trace so far no longer hold all the room's photons.
  if (w.impacts > 0) CELLAR_RETURN_IF_ERROR(DeletePhotonMaps(txn, t, id));
  // Pending blocks for the neighbours: each room's sequence numbers continue from its last.
  std::vector<std::pair<uint32_t, uint64_t>> next_seqs;  // (room, next seq), few per visit
  for (const PendingPhotonBlock& b : w.blocks) {
    auto it = std::find_if(next_seqs.begin(), next_seqs.end(),
                           [&](const auto& e) { return e.first == b.room; });
    if (it == next_seqs.end()) {
      uint64_t first;
      CELLAR_RETURN_IF_ERROR(NextBlockSequence(txn, t.pending, b.room, &first));
      it = next_seqs.emplace(next_seqs.end(), b.room, first);
    }
    CELLAR_RETURN_IF_ERROR(
        WritePendingBlock(txn, t, b.room, it->second++, b.photons.data(), b.photons.size()));
  }
  RoomStats stats;
  CELLAR_RETURN_IF_ERROR(ReadRoomStats(txn, t, id, &stats));
  stats.Add(w.delta);
  CELLAR_RETURN_IF_ERROR(WriteRoomStats(txn, t, id, stats));
  if (w.write_progress) CELLAR_RETURN_IF_ERROR(WriteEmissionProgress(txn, t, id, w.progress));
  // The lights of this room or of rooms seen through it, as records for the neighbours.
  for (size_t i = 0; i < w.visibility.size();) {
    const uint32_t room = w.visibility[i].first;
    std::vector<VisibleLight> list;
    CELLAR_RETURN_IF_ERROR(ReadLightVisibility(txn, t, room, &list));
    const size_t before = list.size();
    for (; i < w.visibility.size() && w.visibility[i].first == room; ++i) {
      const VisibleLight& v = w.visibility[i].second;
      if (std::none_of(list.begin(), list.end(),
                       [&](const VisibleLight& k) { return k.light.id == v.light.id; })) {
        list.push_back(v);
      }
    }
    if (list.size() != before) {
      std::sort(list.begin(), list.end(), [](const VisibleLight& a, const VisibleLight& b) {
        return a.light.id < b.light.id;
      });
      CELLAR_RETURN_IF_ERROR(WriteLightVisibility(txn, t, room, list));
    }
  }
  return Status::OK();
}

}  // namespace cellar
