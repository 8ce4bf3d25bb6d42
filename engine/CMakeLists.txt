cellar_library(cellar_engine
  SOURCES status.cc record.cc env.cc transaction.cc page_alias.cc lmdb_status.cc process_memory.cc hash.cc output_file.cc
  DEPS cellar_base PkgConfig::LMDB PkgConfig::LZ4 PkgConfig::XXHASH)
