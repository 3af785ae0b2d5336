#include "sqlite/sqlite_store.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include <sqlite3.h>

#include "errors/errors.h"
#include "queue/content_hash.h"
#include "store_test_fixture.h"

namespace stipple::queue {
namespace {

namespace fs = std::filesystem;

class SqliteStoreTest : public test::TempDirTest {
 protected:
  SqliteStoreTest() : TempDirTest("store_test") {}

  SqliteStoreParams params() {
    SqliteStoreParams p;
    p.now_ms = [this] { return clock_.load(); };
    return p;
  }

  std::atomic<int64_t> clock_{1'000'000};
};

TEST_F(SqliteStoreTest, DatabaseFromBeforeVersioningIsMigratedInPlace) {
  {
    // The first release's schema, user_version 0, one job in it.
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((dir_ / "stipple.db").c_str(), &db), SQLITE_OK);
    const char* v1 =
        "CREATE TABLE jobs(seq INTEGER PRIMARY KEY AUTOINCREMENT, id TEXT NOT NULL UNIQUE, "
        "status TEXT NOT NULL, input_format TEXT NOT NULL, options_json TEXT NOT NULL, "
        "content_key TEXT NOT NULL, stage TEXT NOT NULL DEFAULT 'queued', fraction REAL NOT NULL "
        "DEFAULT 0, created_ms INTEGER NOT NULL, started_ms INTEGER NOT NULL DEFAULT 0, "
        "finished_ms INTEGER NOT NULL DEFAULT 0, attempts INTEGER NOT NULL DEFAULT 0, worker_id "
        "TEXT NOT NULL DEFAULT '', lease_expires_ms INTEGER NOT NULL DEFAULT 0, result_json TEXT "
        "NOT NULL DEFAULT '', error_json TEXT NOT NULL DEFAULT '', version INTEGER NOT NULL "
        "DEFAULT 0);"
        "CREATE TABLE idempotency(key TEXT PRIMARY KEY, job_id TEXT NOT NULL);"
        "INSERT INTO jobs(id, status, input_format, options_json, content_key, created_ms, "
        "attempts) VALUES('0123456789abcdef0123456789abcdef', 'queued', 'obj', '{}', 'k', 5, 2);";
    ASSERT_EQ(sqlite3_exec(db, v1, nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  SqliteStore store(dir_, params());
  auto job = store.get("0123456789abcdef0123456789abcdef");
  ASSERT_TRUE(job);
  EXPECT_EQ(job->attempts, 2);
  EXPECT_EQ(job->failures, 0);
  EXPECT_NO_THROW(store.check_writable());
}

TEST_F(SqliteStoreTest, DatabaseFromANewerProgramIsRefused) {
  { SqliteStore store(dir_, params()); }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir_ / "stipple.db").c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "PRAGMA user_version = 99", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  EXPECT_THROW(SqliteStore(dir_, params()), Internal);
}

// Found by LeakSanitizer: a constructor that threw after opening kept the connection open.
TEST_F(SqliteStoreTest, RefusedDatabaseLeavesNoFileOpen) {
  { SqliteStore store(dir_, params()); }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir_ / "stipple.db").c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "PRAGMA user_version = 99", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  const auto open_files = [] {
    return std::distance(fs::directory_iterator("/proc/self/fd"), fs::directory_iterator());
  };
  const auto before = open_files();
  for (int i = 0; i < 3; ++i) EXPECT_THROW(SqliteStore(dir_, params()), Internal);
  EXPECT_EQ(open_files(), before);
}

}  // namespace
}  // namespace stipple::queue
