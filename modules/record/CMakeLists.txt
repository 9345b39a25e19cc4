# evp_record: LCM log reader (damage reported with byte offsets), log -> SQLite export, and
# the lcm-logger runner behind evp-record.
evp_add_library(evp_record
  SOURCES src/log_reader.cc src/log2db.cc src/recorder.cc
  LINKS evp_common evp_transport evp_lcmtypes SQLite::SQLite3)

evp_add_app(evp-record SOURCES apps/evp_record_main.cc LINKS evp_record)
evp_add_app(evp-log2db SOURCES apps/evp_log2db_main.cc LINKS evp_record)
