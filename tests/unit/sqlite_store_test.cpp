#include "queue/sqlite_store.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include <sqlite3.h>

#include "errors/errors.h"
#include "queue/content_hash.h"

namespace stipple::queue {
namespace {

namespace fs = std::filesystem;

class SqliteStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("stipple_store_test_" + random_id().substr(0, 12));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  SqliteStoreParams params() {
    SqliteStoreParams p;
    p.now_ms = [this] { return clock_.load(); };
    return p;
  }

  NewJob staged(SqliteStore& store, const std::string& content, const std::string& key = "",
                const std::string& idem = "") {
    fs::path p = store.tmp_dir() / ("upload-" + random_id());
    std::ofstream(p, std::ios::binary) << content;
    NewJob j;
    j.input_format = "obj";
    j.options_json = R"({"points":2000})";
    j.content_key = key.empty() ? sha256_hex(content) : key;
    j.idempotency_key = idem;
    j.staged_input = p;
    return j;
  }

  fs::path dir_;
  std::atomic<int64_t> clock_{1'000'000};
};

TEST(ContentHash, Sha256MatchesKnownVector) {
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(ContentHash, RandomIdsAreValidAndDistinct) {
  std::set<std::string> ids;
  for (int i = 0; i < 100; ++i) {
    std::string id = random_id();
    EXPECT_TRUE(is_valid_id(id));
    ids.insert(id);
  }
  EXPECT_EQ(ids.size(), 100u);
  EXPECT_FALSE(is_valid_id("../../etc/passwd"));
  EXPECT_FALSE(is_valid_id("0123456789abcdef0123456789ABCDEF"));
}

TEST_F(SqliteStoreTest, SubmitQueuesJobAndMovesUploadIntoPlace) {
  SqliteStore store(dir_, params());
  NewJob nj = staged(store, "v 0 0 0\n");
  SubmitResult r = store.submit(nj);
  EXPECT_TRUE(r.created);
  EXPECT_EQ(r.job.status, JobStatus::Queued);
  EXPECT_FALSE(fs::exists(nj.staged_input));
  std::ifstream in(store.input_path(r.job));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "v 0 0 0");
  auto got = store.get(r.job.id);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->options_json, R"({"points":2000})");
  EXPECT_EQ(got->created_ms, 1'000'000);
}

TEST_F(SqliteStoreTest, SameContentKeyReturnsTheExistingJob) {
  SqliteStore store(dir_, params());
  SubmitResult a = store.submit(staged(store, "mesh", "k1"));
  NewJob again = staged(store, "mesh", "k1");
  SubmitResult b = store.submit(again);
  EXPECT_FALSE(b.created);
  EXPECT_EQ(a.job.id, b.job.id);
  EXPECT_FALSE(fs::exists(again.staged_input));
}

TEST_F(SqliteStoreTest, FailedJobIsNotReusedForTheSameContent) {
  SqliteStore store(dir_, params());
  SubmitResult a = store.submit(staged(store, "mesh", "k1"));
  auto c = store.claim("w", 1000);
  ASSERT_TRUE(c);
  ASSERT_TRUE(store.fail(a.job.id, c->attempts, R"({"detail":"bad"})", AttemptEnd::Failed));
  SubmitResult b = store.submit(staged(store, "mesh", "k1"));
  EXPECT_TRUE(b.created);
  EXPECT_NE(a.job.id, b.job.id);
}

TEST_F(SqliteStoreTest, SameIdempotencyKeyReturnsTheSameJob) {
  SqliteStore store(dir_, params());
  SubmitResult a = store.submit(staged(store, "mesh A", "", "idem-1"));
  SubmitResult b = store.submit(staged(store, "mesh B", "", "idem-1"));
  EXPECT_TRUE(a.created);
  EXPECT_FALSE(b.created);
  EXPECT_EQ(a.job.id, b.job.id);
}

TEST_F(SqliteStoreTest, ClaimTakesOldestFirstAndCountsAttempts) {
  SqliteStore store(dir_, params());
  SubmitResult a = store.submit(staged(store, "a"));
  SubmitResult b = store.submit(staged(store, "b"));
  auto c1 = store.claim("w1", 1000);
  auto c2 = store.claim("w2", 1000);
  ASSERT_TRUE(c1 && c2);
  EXPECT_EQ(c1->id, a.job.id);
  EXPECT_EQ(c2->id, b.job.id);
  EXPECT_EQ(c1->attempts, 1);
  EXPECT_EQ(c1->status, JobStatus::Running);
  EXPECT_EQ(c1->worker_id, "w1");
  EXPECT_FALSE(store.claim("w3", 1000));
}

TEST_F(SqliteStoreTest, ConcurrentClaimersFromTwoConnectionsNeverShareAJob) {
  constexpr int kJobs = 60;
  {
    SqliteStore store(dir_, params());
    for (int i = 0; i < kJobs; ++i) store.submit(staged(store, "job " + std::to_string(i)));
  }
  std::mutex mu;
  std::vector<std::string> claimed;
  auto claimer = [&](const std::string& name) {
    SqliteStore store(dir_);  // own connection, as another process would have
    while (auto job = store.claim(name, 60000)) {
      std::lock_guard lock(mu);
      claimed.push_back(job->id);
    }
  };
  std::thread t1(claimer, "w1"), t2(claimer, "w2"), t3(claimer, "w3");
  t1.join();
  t2.join();
  t3.join();
  std::set<std::string> unique(claimed.begin(), claimed.end());
  EXPECT_EQ(claimed.size(), size_t(kJobs));
  EXPECT_EQ(unique.size(), size_t(kJobs));
}

TEST_F(SqliteStoreTest, ExpiredLeaseIsQueuedAgainAndOldAttemptIsFenced) {
  SqliteStore store(dir_, params());
  SubmitResult a = store.submit(staged(store, "a"));
  auto first = store.claim("w1", 1000);
  ASSERT_TRUE(first);
  EXPECT_TRUE(store.heartbeat(a.job.id, first->attempts, 1000, "load", 0.5));
  clock_ += 1001;
  auto second = store.claim("w2", 1000);
  ASSERT_TRUE(second);
  EXPECT_EQ(second->id, a.job.id);
  EXPECT_EQ(second->attempts, 2);
  // The first attempt lost its job: every write of it is refused.
  EXPECT_FALSE(store.heartbeat(a.job.id, first->attempts, 1000, "relaxation", 0.9));
  fs::create_directories(store.staging_dir(a.job.id, first->attempts));
  EXPECT_FALSE(store.complete(a.job.id, first->attempts, "{}"));
  EXPECT_FALSE(fs::exists(store.result_dir(a.job.id)));
  fs::create_directories(store.staging_dir(a.job.id, second->attempts));
  std::ofstream(store.staging_dir(a.job.id, second->attempts) / "stats.json") << "{}";
  EXPECT_TRUE(store.complete(a.job.id, second->attempts, R"({"points":5})"));
  EXPECT_TRUE(fs::exists(store.result_dir(a.job.id) / "stats.json"));
  EXPECT_FALSE(fs::exists(store.staging_dir(a.job.id, first->attempts)))
      << "the lost attempt's output is cleaned up";
  auto done = store.get(a.job.id);
  EXPECT_EQ(done->status, JobStatus::Succeeded);
  EXPECT_EQ(done->result_json, R"({"points":5})");
  // Completion happens once.
  EXPECT_FALSE(store.complete(a.job.id, second->attempts, "{}"));
}

TEST_F(SqliteStoreTest, LostLeasesAreNotChargedAndFailOnlyAfterTheirOwnBound) {
  SqliteStoreParams p = params();
  p.retry.max_interruptions = 5;
  SqliteStore store(dir_, p);
  SubmitResult a = store.submit(staged(store, "a"));
  for (int i = 0; i < 5; ++i) {
    auto c = store.claim("w", 1000);
    ASSERT_TRUE(c) << "attempt " << i + 1 << ": lost leases do not use up the job's attempts";
    EXPECT_EQ(c->attempts, i + 1);
    EXPECT_EQ(c->failures, 0);
    clock_ += 2000;
  }
  EXPECT_EQ(store.requeue_expired(), 1);
  auto job = store.get(a.job.id);
  EXPECT_EQ(job->status, JobStatus::Failed);
  auto problem = nlohmann::json::parse(job->error_json);
  EXPECT_EQ(problem["fault"], "internal");
  EXPECT_NE(problem["detail"].get<std::string>().find("interrupted 5 times"), std::string::npos);
  EXPECT_FALSE(store.claim("w", 1000));
}

TEST_F(SqliteStoreTest, ServerStopsDoNotUseUpTheJobsAttempts) {
  // Regression: the third release (server shutting down its workers) failed the job with
  // "attempt 3 of 3 was interrupted".
  SqliteStore store(dir_, params());
  SubmitResult a = store.submit(staged(store, "a"));
  for (int i = 0; i < 4; ++i) {
    auto c = store.claim("w", 60000);
    ASSERT_TRUE(c) << "claim " << i + 1;
    ASSERT_TRUE(store.release(a.job.id, c->attempts));
    EXPECT_EQ(store.get(a.job.id)->status, JobStatus::Queued);
  }
  auto c = store.claim("w", 60000);
  ASSERT_TRUE(c);
  ASSERT_EQ(store.release_worker("w"), 1);
  EXPECT_EQ(store.get(a.job.id)->status, JobStatus::Queued) << "a killed worker is not charged";
  EXPECT_EQ(store.get(a.job.id)->failures, 0);
}

TEST_F(SqliteStoreTest, CrashesAreChargedAndInterruptionsBetweenThemAreNot) {
  SqliteStore store(dir_, params());
  SubmitResult a = store.submit(staged(store, "a"));
  for (int crash = 1; crash <= 3; ++crash) {
    auto c = store.claim("w", 60000);
    ASSERT_TRUE(c);
    ASSERT_TRUE(store.release(a.job.id, c->attempts));
    c = store.claim("w", 60000);
    ASSERT_TRUE(c);
    ASSERT_TRUE(store.fail(a.job.id, c->attempts, R"({"detail":"crash"})", AttemptEnd::Crashed));
    auto job = store.get(a.job.id);
    EXPECT_EQ(job->failures, crash);
    EXPECT_EQ(job->status, crash < 3 ? JobStatus::Queued : JobStatus::Failed);
  }
  EXPECT_EQ(store.get(a.job.id)->error_json, R"({"detail":"crash"})");
}

TEST_F(SqliteStoreTest, ExpiredAttemptsFolderIsRemovedButALaterAttemptsIsKept) {
  SqliteStore store(dir_, params());
  SubmitResult a = store.submit(staged(store, "a"));
  auto first = store.claim("w1", 1000);
  fs::create_directories(store.staging_dir(a.job.id, first->attempts));
  clock_ += 2000;
  EXPECT_EQ(store.requeue_expired(), 1);
  EXPECT_FALSE(fs::exists(store.staging_dir(a.job.id, first->attempts)))
      << "regression: the attempt-1 folder of a killed worker stayed behind";
  auto second = store.claim("w2", 60000);
  fs::create_directories(store.staging_dir(a.job.id, second->attempts));
  fs::create_directories(store.staging_dir(a.job.id, second->attempts + 1));  // a later claim's
  ASSERT_EQ(store.release_worker("w2"), 1);
  EXPECT_FALSE(fs::exists(store.staging_dir(a.job.id, second->attempts)));
  EXPECT_TRUE(fs::exists(store.staging_dir(a.job.id, second->attempts + 1)));
}

TEST_F(SqliteStoreTest, HeartbeatKeepsTheLeaseAlive) {
  SqliteStore store(dir_, params());
  store.submit(staged(store, "a"));
  auto c = store.claim("w", 1000);
  for (int i = 0; i < 5; ++i) {
    clock_ += 800;
    ASSERT_TRUE(store.heartbeat(c->id, c->attempts, 1000, "relaxation", 0.1 * i));
  }
  EXPECT_EQ(store.requeue_expired(), 0);
  auto job = store.get(c->id);
  EXPECT_EQ(job->status, JobStatus::Running);
  EXPECT_EQ(job->stage, "relaxation");
  EXPECT_NEAR(job->fraction, 0.4, 1e-12);
}

TEST_F(SqliteStoreTest, RetryableFailureRequeuesUntilAttemptsRunOut) {
  SqliteStore store(dir_, params());
  SubmitResult a = store.submit(staged(store, "a"));
  for (int i = 1; i <= 3; ++i) {
    auto c = store.claim("w", 1000);
    ASSERT_TRUE(c);
    ASSERT_TRUE(store.fail(a.job.id, c->attempts, R"({"detail":"crash"})", AttemptEnd::Crashed));
    EXPECT_EQ(store.get(a.job.id)->status, i < 3 ? JobStatus::Queued : JobStatus::Failed);
    EXPECT_EQ(store.get(a.job.id)->failures, i);
  }
}

TEST_F(SqliteStoreTest, InputFaultFailsAtOnce) {
  SqliteStore store(dir_, params());
  SubmitResult a = store.submit(staged(store, "a"));
  auto c = store.claim("w", 1000);
  ASSERT_TRUE(store.fail(a.job.id, c->attempts, R"({"fault":"input"})", AttemptEnd::Failed));
  auto job = store.get(a.job.id);
  EXPECT_EQ(job->status, JobStatus::Failed);
  EXPECT_EQ(job->error_json, R"({"fault":"input"})");
}

TEST_F(SqliteStoreTest, DeadWorkerJobsAreQueuedAgainAtOnce) {
  SqliteStore store(dir_, params());
  SubmitResult a = store.submit(staged(store, "a"));
  SubmitResult b = store.submit(staged(store, "b"));
  auto ca = store.claim("dead", 60000);
  auto cb = store.claim("alive", 60000);
  EXPECT_EQ(store.release_worker("dead"), 1);
  EXPECT_EQ(store.get(a.job.id)->status, JobStatus::Queued);
  EXPECT_EQ(store.get(b.job.id)->status, JobStatus::Running);
  EXPECT_FALSE(store.heartbeat(a.job.id, ca->attempts, 1000, "x", 0));
  auto again = store.claim("new", 60000);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->id, a.job.id);
  EXPECT_EQ(again->attempts, 2);
}

TEST_F(SqliteStoreTest, CancelStopsRunningJobAndDeleteRemovesFinishedOne) {
  SqliteStore store(dir_, params());
  SubmitResult a = store.submit(staged(store, "a", "", "idem"));
  auto c = store.claim("w", 60000);
  EXPECT_EQ(store.cancel_or_delete(a.job.id), RemoveOutcome::Canceled);
  EXPECT_EQ(store.get(a.job.id)->status, JobStatus::Canceled);
  EXPECT_FALSE(store.heartbeat(a.job.id, c->attempts, 1000, "x", 0));
  EXPECT_EQ(store.cancel_or_delete(a.job.id), RemoveOutcome::Deleted);
  EXPECT_FALSE(store.get(a.job.id));
  EXPECT_FALSE(fs::exists(dir_ / "jobs" / a.job.id));
  EXPECT_EQ(store.cancel_or_delete(a.job.id), RemoveOutcome::NotFound);
  // The idempotency key went with the job.
  EXPECT_TRUE(store.submit(staged(store, "a2", "", "idem")).created);
}

TEST_F(SqliteStoreTest, ListIsNewestFirstAndPaginates) {
  SqliteStore store(dir_, params());
  std::vector<std::string> ids;
  for (int i = 0; i < 5; ++i) ids.push_back(store.submit(staged(store, std::to_string(i))).job.id);
  auto page1 = store.list(2, "");
  ASSERT_EQ(page1.size(), 2u);
  EXPECT_EQ(page1[0].id, ids[4]);
  EXPECT_EQ(page1[1].id, ids[3]);
  auto page2 = store.list(2, page1[1].id);
  ASSERT_EQ(page2.size(), 2u);
  EXPECT_EQ(page2[0].id, ids[2]);
  auto page3 = store.list(2, page2[1].id);
  ASSERT_EQ(page3.size(), 1u);
  EXPECT_EQ(page3[0].id, ids[0]);
}

TEST_F(SqliteStoreTest, StateSurvivesReopening) {
  std::string id;
  {
    SqliteStore store(dir_, params());
    id = store.submit(staged(store, "a")).job.id;
    store.claim("w", 60000);
  }
  SqliteStore again(dir_, params());
  auto job = again.get(id);
  ASSERT_TRUE(job);
  EXPECT_EQ(job->status, JobStatus::Running);
  QueueCounts c = again.counts();
  EXPECT_EQ(c.by_status[int(JobStatus::Running)], 1);
  EXPECT_EQ(c.by_status[int(JobStatus::Queued)], 0);
}

TEST_F(SqliteStoreTest, CountsSumJobSecondsOfSucceededJobs) {
  SqliteStore store(dir_, params());
  store.submit(staged(store, "a"));
  auto c = store.claim("w", 60000);
  clock_ += 2500;
  fs::create_directories(store.staging_dir(c->id, c->attempts));
  ASSERT_TRUE(store.complete(c->id, c->attempts, "{}"));
  QueueCounts n = store.counts();
  EXPECT_EQ(n.succeeded_count, 1);
  EXPECT_DOUBLE_EQ(n.succeeded_seconds_sum, 2.5);
}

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

}  // namespace
}  // namespace stipple::queue
