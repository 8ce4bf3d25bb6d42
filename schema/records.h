// Every record header of schema/ at once. It exists for the files not yet moved to the headers
// they use (render/photon_map.h, render/irradiance.cc); new code includes the header of the
// concept it needs: record_format.h, meta_records.h, room.h, room_codec.h, room_grid_record.h,
// photon_packing.h, photon_map_record.h, pending_records.h, room_stats.h, trace_records.h.
#pragma once

#include "schema/meta_records.h"
#include "schema/pending_records.h"
#include "schema/photon_map_record.h"
#include "schema/photon_packing.h"
#include "schema/record_format.h"
#include "schema/room.h"
#include "schema/room_codec.h"
#include "schema/room_grid_record.h"
#include "schema/room_stats.h"
#include "schema/trace_records.h"
