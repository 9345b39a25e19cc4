#include "evp/record/log2db.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>

#include "../camera/process.h"
#include "../camera/test_images.h"
#include "evp/record/log_reader.h"
#include "log_fixture.h"

namespace evp::record {
namespace {

using test::TempDir;

/// Runs one query, returns the first column of every row as text.
std::vector<std::string> Query(const std::string& db_path, const std::string& sql) {
  sqlite3* db = nullptr;
  std::vector<std::string> out;
  EXPECT_EQ(sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << sqlite3_errmsg(db) << " in " << sql;
  } else {
    while (sqlite3_step(st) == SQLITE_ROW) {
      const unsigned char* t = sqlite3_column_text(st, 0);
      out.push_back(t ? reinterpret_cast<const char*>(t) : "NULL");
    }
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return out;
}

std::string One(const std::string& db, const std::string& sql) {
  const auto rows = Query(db, sql);
  return rows.empty() ? "<none>" : rows[0];
}

std::vector<LogEvent> ReadAll(const std::string& path) {
  LogReader r(path);
  std::vector<LogEvent> out;
  LogEvent e;
  while (r.Next(&e)) out.push_back(e);
  EXPECT_TRUE(r.damage().empty());
  return out;
}

TEST(LogReader, ReadsWhatLcmLogFileWrote) {
  TempDir dir;
  const test::FixtureLog f = test::WriteFixtureLog(dir / "a.lcm");
  const std::vector<LogEvent> events = ReadAll(dir / "a.lcm");
  ASSERT_EQ(static_cast<int>(events.size()), f.total);
  lcm::LogFile lf(dir / "a.lcm", "r");
  for (const LogEvent& e : events) {
    const lcm::LogEvent* le = lf.readNextEvent();
    ASSERT_NE(le, nullptr);
    EXPECT_EQ(e.channel, le->channel);
    EXPECT_EQ(e.utime, le->timestamp);
    EXPECT_EQ(e.event_number, le->eventnum);
    ASSERT_EQ(static_cast<int>(e.data.size()), le->datalen);
    EXPECT_EQ(0, std::memcmp(e.data.data(), le->data, e.data.size()));
  }
  EXPECT_EQ(lf.readNextEvent(), nullptr);
  EXPECT_THROW(LogReader(dir / "missing.lcm"), RecordError);
}

TEST(Log2Db, RowCountsAndDecodedColumns) {
  TempDir dir;
  const test::FixtureLog f = test::WriteFixtureLog(dir / "a.lcm");
  const Log2DbReport r = ExportLogToDb(dir / "a.lcm", dir / "a.sqlite");
  EXPECT_TRUE(r.damage.empty());
  EXPECT_EQ(r.events, f.total);
  for (const auto& [table, n] : f.per_table) {
    EXPECT_EQ(r.rows.at(table), n) << table;
    EXPECT_EQ(One(dir / "a.sqlite", "SELECT COUNT(*) FROM " + table), std::to_string(n)) << table;
  }
  EXPECT_EQ(r.unknown.at("SOMETHING_ELSE"), f.unknown);
  const std::string db = dir / "a.sqlite";
  EXPECT_EQ(One(db, "SELECT COUNT(*) FROM image WHERE channel = 'IMAGE/d2'"), "4");
  EXPECT_EQ(One(db, "SELECT size FROM image WHERE channel = 'IMAGE' AND seq = 3"), std::to_string(2000 + 3 * 37));
  EXPECT_EQ(One(db, "SELECT width || 'x' || height FROM image LIMIT 1"), "640x380");
  EXPECT_EQ(One(db, "SELECT COUNT(*) FROM image WHERE data IS NOT NULL"), "0");
  EXPECT_EQ(One(db, "SELECT position_m_0 FROM pose WHERE seq = 4"), "2.0");
  EXPECT_EQ(One(db, "SELECT baro_altitude_m FROM telemetry LIMIT 1"), "12.5");
  EXPECT_EQ(One(db, "SELECT acks FROM telemetry LIMIT 1"), "[{\"command_id\":7,\"accepted\":true,\"reason\":\"\"}]");
  EXPECT_EQ(One(db, "SELECT camera_width FROM mission_cmd"), "320");
  EXPECT_EQ(One(db, "SELECT map_path FROM mission_cmd"), "/maps/field.evpmap");
  EXPECT_NE(One(db, "SELECT mission_waypoints FROM mission_cmd").find("\"position_m\":[4,0,0]"), std::string::npos);
  EXPECT_EQ(One(db, "SELECT counters FROM node_status"), "[{\"name\":\"tx.IMAGE.ok\",\"value\":40}]");
  EXPECT_EQ(One(db, "SELECT unknown FROM channels WHERE channel = 'SOMETHING_ELSE'"), std::to_string(f.unknown));
  EXPECT_EQ(One(db, "SELECT messages FROM channels WHERE channel = 'POSE'"), "20");
  EXPECT_EQ(One(db, "SELECT value FROM log_info WHERE key = 'intact'"), "yes");
  // Indexed by utime.
  EXPECT_EQ(One(db, "SELECT COUNT(*) FROM sqlite_master WHERE type = 'index' AND name = 'image_utime'"), "1");
  // utime order queries work.
  EXPECT_EQ(One(db, "SELECT seq FROM pose ORDER BY utime DESC LIMIT 1"), "19");
}

TEST(Log2Db, WithImagesStoresTheBytes) {
  TempDir dir;
  test::WriteFixtureLog(dir / "a.lcm", 6);
  Log2DbOptions o;
  o.with_images = true;
  ExportLogToDb(dir / "a.lcm", dir / "a.sqlite", o);
  EXPECT_EQ(One(dir / "a.sqlite", "SELECT COUNT(*) FROM image WHERE length(data) = size"), "7");  // 6 + 1 on IMAGE/d2
  const evp::image_t m = test::MakeImageMsg(2, 0, 2000 + 2 * 37);
  std::string hex;
  char b[4];
  for (int i = 0; i < 4; ++i) {
    std::snprintf(b, sizeof b, "%02X", m.data[static_cast<std::size_t>(i)]);
    hex += b;
  }
  EXPECT_EQ(One(dir / "a.sqlite", "SELECT hex(substr(data, 1, 4)) FROM image WHERE seq = 2"), hex);
}

TEST(Log2Db, TruncatedLogExportsThePrefixAndReportsTheOffset) {
  TempDir dir;
  const test::FixtureLog f = test::WriteFixtureLog(dir / "a.lcm");
  const std::vector<LogEvent> events = ReadAll(dir / "a.lcm");
  // Cut the file in the middle of event 30's data.
  const LogEvent& cut_at = events[30];
  std::filesystem::resize_file(dir / "a.lcm", static_cast<uintmax_t>(cut_at.offset + 28 + 10));
  const Log2DbReport r = ExportLogToDb(dir / "a.lcm", dir / "a.sqlite");
  EXPECT_EQ(r.events, 30);
  ASSERT_EQ(r.damage.size(), 1u);
  EXPECT_EQ(r.damage[0].offset, cut_at.offset);
  EXPECT_NE(r.damage[0].reason.find("truncated"), std::string::npos) << r.damage[0].reason;
  int64_t rows = 0;
  for (const auto& kv : r.rows) rows += kv.second;
  int unknown_before = 0;
  for (int i = 0; i < 30; ++i) unknown_before += events[i].channel == "SOMETHING_ELSE";
  EXPECT_EQ(rows + unknown_before, 30);
  EXPECT_EQ(One(dir / "a.sqlite", "SELECT value FROM log_info WHERE key = 'intact'"), "no");
  EXPECT_NE(One(dir / "a.sqlite", "SELECT value FROM log_info WHERE key = 'damage'")
                .find("offset " + std::to_string(cut_at.offset)), std::string::npos);
  // Cut inside a header too.
  std::filesystem::resize_file(dir / "a.lcm", static_cast<uintmax_t>(events[10].offset + 5));
  const Log2DbReport r2 = ExportLogToDb(dir / "a.lcm", dir / "b.sqlite");
  EXPECT_EQ(r2.events, 10);
  ASSERT_EQ(r2.damage.size(), 1u);
  EXPECT_EQ(r2.damage[0].offset, events[10].offset);
  (void)f;
}

TEST(Log2Db, CorruptSyncWordIsSkippedWithResyncOrStopsWithout) {
  TempDir dir;
  const test::FixtureLog f = test::WriteFixtureLog(dir / "a.lcm");
  const std::vector<LogEvent> events = ReadAll(dir / "a.lcm");
  {
    std::fstream io(dir / "a.lcm", std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(events[20].offset);
    io.write("\x00\x11\x22\x33", 4);
  }
  const Log2DbReport r = ExportLogToDb(dir / "a.lcm", dir / "a.sqlite");
  EXPECT_EQ(r.events, f.total - 1);
  ASSERT_EQ(r.damage.size(), 1u);
  EXPECT_EQ(r.damage[0].offset, events[20].offset);
  EXPECT_EQ(r.damage[0].skipped_bytes, events[21].offset - events[20].offset);
  EXPECT_NE(r.damage[0].reason.find("bad sync word 0x00112233"), std::string::npos) << r.damage[0].reason;
  Log2DbOptions no_resync;
  no_resync.resync = false;
  const Log2DbReport r2 = ExportLogToDb(dir / "a.lcm", dir / "b.sqlite", no_resync);
  EXPECT_EQ(r2.events, 20);
  ASSERT_EQ(r2.damage.size(), 1u);
}

TEST(Log2Db, UndecodablePayloadIsCountedNotFatal) {
  TempDir dir;
  {
    lcm::LogFile log(dir / "a.lcm", "w");
    test::WriteMessage(&log, "POSE", test::MakePoseMsg(0, 1), 1);
    // A pose fingerprint followed by too few bytes.
    evp::pose_t p = test::MakePoseMsg(1, 2);
    std::vector<uint8_t> buf(static_cast<std::size_t>(p.getEncodedSize()));
    p.encode(buf.data(), 0, static_cast<int>(buf.size()));
    buf.resize(20);
    lcm::LogEvent e;
    e.timestamp = 2;
    e.channel = "POSE";
    e.datalen = static_cast<int32_t>(buf.size());
    e.data = buf.data();
    log.writeEvent(&e);
    test::WriteMessage(&log, "POSE", test::MakePoseMsg(2, 3), 3);
  }
  const Log2DbReport r = ExportLogToDb(dir / "a.lcm", dir / "a.sqlite");
  EXPECT_EQ(r.rows.at("pose"), 2);
  EXPECT_EQ(r.undecodable.at("POSE"), 1);
  EXPECT_TRUE(r.damage.empty());
}

TEST(Log2DbApp, ExitStatusSaysWhatHappened) {
  TempDir dir;
  const std::string bin = test::BinDir() + "/evp-log2db";
  test::WriteFixtureLog(dir / "a.lcm");
  const test::ProcessResult ok = test::RunProcess({bin, dir / "a.lcm", dir / "a.sqlite"}, dir.path());
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("table image: 44 rows"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("unknown type on channel SOMETHING_ELSE: 4 events"), std::string::npos) << ok.out;
  const std::vector<LogEvent> events = ReadAll(dir / "a.lcm");
  std::filesystem::resize_file(dir / "a.lcm", static_cast<uintmax_t>(events[12].offset + 40));
  const test::ProcessResult bad = test::RunProcess({bin, dir / "a.lcm", dir / "b.sqlite"}, dir.path());
  EXPECT_EQ(bad.exit_code, 3);
  EXPECT_NE(bad.err.find("byte offset " + std::to_string(events[12].offset)), std::string::npos) << bad.err;
  EXPECT_EQ(One(dir / "b.sqlite", "SELECT value FROM log_info WHERE key = 'events'"), "12");
  EXPECT_EQ(test::RunProcess({bin, dir / "missing.lcm", dir / "c.sqlite"}, dir.path()).exit_code, 1);
  EXPECT_EQ(test::RunProcess({bin, dir / "a.lcm"}, dir.path()).exit_code, 2);
  EXPECT_EQ(test::RunProcess({bin, "--bogus", dir / "a.lcm", dir / "c.sqlite"}, dir.path()).exit_code, 2);
}

}  // namespace
}  // namespace evp::record
