cellar_library(cellar_schema
  SOURCES record_format.cc meta_records.cc room.cc room_codec.cc room_grid_record.cc
          photon_packing.cc photon_map_record.cc intensity_table.cc room_stats.cc trace_records.cc impact_layouts.cc building_db.cc room_work.cc digest.cc
  DEPS cellar_engine)
