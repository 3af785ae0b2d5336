#include "sqlite/sqlite_store.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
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

// Status reads take a read-only connection of their own: a write of this store that waits for
// another process's write lock (here a raw connection holding BEGIN IMMEDIATE) does not hold
// them up.
TEST_F(SqliteStoreTest, ReadsDoNotWaitForAWriteThatWaitsForTheLock) {
  SqliteStoreParams p = params();
  p.busy_timeout_ms = 3000;
  SqliteStore store(dir_, p);
  fs::path staged = store.tmp_dir() / "upload";
  std::ofstream(staged) << "v 0 0 0\n";
  const std::string id = store.submit({"obj", "{}", "", "", staged}).job.id;

  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open((dir_ / "stipple.db").c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr), SQLITE_OK);
  std::atomic<bool> writing{true};
  std::thread writer([&] {
    EXPECT_THROW(store.check_writable(), Internal);  // waits out busy_timeout_ms, then fails
    writing = false;
  });
  // Reads all through the writer's 3 s wait: none may wait for it.
  double slowest = 0;
  int reads = 0;
  while (writing) {
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(store.get(id).has_value());
    EXPECT_EQ(store.list(10, "").size(), 1u);
    slowest = std::max(
        slowest, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    ++reads;
  }
  writer.join();
  sqlite3_exec(other, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(other);
  EXPECT_GT(reads, 10);
  EXPECT_LT(slowest, 1.0);
}

}  // namespace
}  // namespace stipple::queue
