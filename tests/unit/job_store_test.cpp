// The JobStore contract, run against every store: SQLite (a file in a temporary folder) and
// PostgreSQL (a real server the tests start, tests/support/pg_test_server.h; skipped with a
// message when PostgreSQL is not installed). Clocks are injected to expire leases without sleeps.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "pg_test_server.h"
#include "postgresql/pg_store.h"
#include "queue/content_hash.h"
#include "sqlite/sqlite_store.h"

namespace stipple::queue {
namespace {

namespace fs = std::filesystem;

class JobStoreTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("stipple_store_test_" + random_id().substr(0, 12));
    fs::create_directories(dir_);
    if (GetParam() == "postgresql") {
      std::string why;
      std::string server = test::shared_pg_url(&why);
      if (server.empty()) GTEST_SKIP() << why;
      url_ = test::create_test_database(server);
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A store on this test's database and folder; a new connection each time.
  std::unique_ptr<JobStore> open(RetryPolicy retry = {}, bool test_clock = true) {
    std::function<int64_t()> clock;
    if (test_clock) clock = [this] { return clock_.load(); };
    if (GetParam() == "postgresql") {
      return std::make_unique<PgStore>(url_, dir_, PgStoreParams{retry, clock});
    }
    SqliteStoreParams p;
    p.retry = retry;
    p.now_ms = clock;
    return std::make_unique<SqliteStore>(dir_, p);
  }

  NewJob staged(JobStore& store, const std::string& content, const std::string& key = "",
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
  std::string url_;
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

TEST_P(JobStoreTest, SubmitQueuesJobAndMovesUploadIntoPlace) {
  auto owned = open();
  JobStore& store = *owned;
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

TEST_P(JobStoreTest, SameContentKeyReturnsTheExistingJob) {
  auto owned = open();
  JobStore& store = *owned;
  SubmitResult a = store.submit(staged(store, "mesh", "k1"));
  NewJob again = staged(store, "mesh", "k1");
  SubmitResult b = store.submit(again);
  EXPECT_FALSE(b.created);
  EXPECT_EQ(a.job.id, b.job.id);
  EXPECT_FALSE(fs::exists(again.staged_input));
}

TEST_P(JobStoreTest, FailedJobIsNotReusedForTheSameContent) {
  auto owned = open();
  JobStore& store = *owned;
  SubmitResult a = store.submit(staged(store, "mesh", "k1"));
  auto c = store.claim("w", 1000);
  ASSERT_TRUE(c);
  ASSERT_TRUE(store.fail(a.job.id, c->attempts, R"({"detail":"bad"})", AttemptEnd::Failed));
  SubmitResult b = store.submit(staged(store, "mesh", "k1"));
  EXPECT_TRUE(b.created);
  EXPECT_NE(a.job.id, b.job.id);
}

TEST_P(JobStoreTest, SameIdempotencyKeyReturnsTheSameJob) {
  auto owned = open();
  JobStore& store = *owned;
  SubmitResult a = store.submit(staged(store, "mesh A", "", "idem-1"));
  SubmitResult b = store.submit(staged(store, "mesh B", "", "idem-1"));
  EXPECT_TRUE(a.created);
  EXPECT_FALSE(b.created);
  EXPECT_EQ(a.job.id, b.job.id);
}

TEST_P(JobStoreTest, ClaimTakesOldestFirstAndCountsAttempts) {
  auto owned = open();
  JobStore& store = *owned;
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

TEST_P(JobStoreTest, ConcurrentClaimersFromTwoConnectionsNeverShareAJob) {
  constexpr int kJobs = 60;
  {
    auto owned = open();
    JobStore& store = *owned;
    for (int i = 0; i < kJobs; ++i) store.submit(staged(store, "job " + std::to_string(i)));
  }
  std::mutex mu;
  std::vector<std::string> claimed;
  auto claimer = [&](const std::string& name) {
    auto owned = open(RetryPolicy{}, false);  // own connection, as another process would have
    JobStore& store = *owned;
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

TEST_P(JobStoreTest, ExpiredLeaseIsQueuedAgainAndOldAttemptIsFenced) {
  auto owned = open();
  JobStore& store = *owned;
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

TEST_P(JobStoreTest, LostLeasesAreNotChargedAndFailOnlyAfterTheirOwnBound) {
  RetryPolicy retry;
  retry.max_interruptions = 5;
  auto owned = open(retry);
  JobStore& store = *owned;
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

TEST_P(JobStoreTest, ServerStopsDoNotUseUpTheJobsAttempts) {
  // Regression: the third release (server shutting down its workers) failed the job with
  // "attempt 3 of 3 was interrupted".
  auto owned = open();
  JobStore& store = *owned;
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

TEST_P(JobStoreTest, CrashesAreChargedAndInterruptionsBetweenThemAreNot) {
  auto owned = open();
  JobStore& store = *owned;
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

TEST_P(JobStoreTest, ExpiredAttemptsFolderIsRemovedButALaterAttemptsIsKept) {
  auto owned = open();
  JobStore& store = *owned;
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

TEST_P(JobStoreTest, HeartbeatKeepsTheLeaseAlive) {
  auto owned = open();
  JobStore& store = *owned;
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

TEST_P(JobStoreTest, RetryableFailureRequeuesUntilAttemptsRunOut) {
  auto owned = open();
  JobStore& store = *owned;
  SubmitResult a = store.submit(staged(store, "a"));
  for (int i = 1; i <= 3; ++i) {
    auto c = store.claim("w", 1000);
    ASSERT_TRUE(c);
    ASSERT_TRUE(store.fail(a.job.id, c->attempts, R"({"detail":"crash"})", AttemptEnd::Crashed));
    EXPECT_EQ(store.get(a.job.id)->status, i < 3 ? JobStatus::Queued : JobStatus::Failed);
    EXPECT_EQ(store.get(a.job.id)->failures, i);
  }
}

TEST_P(JobStoreTest, InputFaultFailsAtOnce) {
  auto owned = open();
  JobStore& store = *owned;
  SubmitResult a = store.submit(staged(store, "a"));
  auto c = store.claim("w", 1000);
  ASSERT_TRUE(store.fail(a.job.id, c->attempts, R"({"fault":"input"})", AttemptEnd::Failed));
  auto job = store.get(a.job.id);
  EXPECT_EQ(job->status, JobStatus::Failed);
  EXPECT_EQ(job->error_json, R"({"fault":"input"})");
}

TEST_P(JobStoreTest, DeadWorkerJobsAreQueuedAgainAtOnce) {
  auto owned = open();
  JobStore& store = *owned;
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

TEST_P(JobStoreTest, CancelStopsRunningJobAndDeleteRemovesFinishedOne) {
  auto owned = open();
  JobStore& store = *owned;
  SubmitResult a = store.submit(staged(store, "a", "", "idem"));
  auto c = store.claim("w", 60000);
  EXPECT_EQ(store.cancel_or_delete(a.job.id), RemoveOutcome::Canceled);
  EXPECT_EQ(store.get(a.job.id)->status, JobStatus::Canceled);
  EXPECT_FALSE(store.heartbeat(a.job.id, c->attempts, 1000, "x", 0));
  EXPECT_EQ(store.cancel_or_delete(a.job.id), RemoveOutcome::Deleted);
  EXPECT_FALSE(store.get(a.job.id));
  EXPECT_FALSE(fs::exists(store.result_dir(a.job.id).parent_path()));
  EXPECT_EQ(store.cancel_or_delete(a.job.id), RemoveOutcome::NotFound);
  // The idempotency key went with the job.
  EXPECT_TRUE(store.submit(staged(store, "a2", "", "idem")).created);
}

TEST_P(JobStoreTest, ListIsNewestFirstAndPaginates) {
  auto owned = open();
  JobStore& store = *owned;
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

TEST_P(JobStoreTest, StateSurvivesReopening) {
  std::string id;
  {
    auto owned = open();
    JobStore& store = *owned;
    id = store.submit(staged(store, "a")).job.id;
    store.claim("w", 60000);
  }
  auto reopened = open();
  JobStore& again = *reopened;
  auto job = again.get(id);
  ASSERT_TRUE(job);
  EXPECT_EQ(job->status, JobStatus::Running);
  QueueCounts c = again.counts();
  EXPECT_EQ(c.by_status[int(JobStatus::Running)], 1);
  EXPECT_EQ(c.by_status[int(JobStatus::Queued)], 0);
}

TEST_P(JobStoreTest, CountsSumJobSecondsOfSucceededJobs) {
  auto owned = open();
  JobStore& store = *owned;
  store.submit(staged(store, "a"));
  auto c = store.claim("w", 60000);
  clock_ += 2500;
  fs::create_directories(store.staging_dir(c->id, c->attempts));
  ASSERT_TRUE(store.complete(c->id, c->attempts, "{}"));
  QueueCounts n = store.counts();
  EXPECT_EQ(n.succeeded_count, 1);
  EXPECT_DOUBLE_EQ(n.succeeded_seconds_sum, 2.5);
}

TEST_P(JobStoreTest, AnnouncesItsWritesToWaiters) {
  auto owned = open();
  JobStore& store = *owned;
  store.wait_job_changes(0);  // a first wait may say "everything" (nothing announced yet)
  store.wait_for_queued(0);
  SubmitResult s = store.submit(staged(store, "a"));
  EXPECT_TRUE(store.wait_for_queued(10000)) << "a queued job wakes an idle worker";
  std::set<std::string> seen;
  auto collect = [&] {
    JobChanges c = store.wait_job_changes(10000);
    seen.insert(c.ids.begin(), c.ids.end());
    return c;
  };
  collect();
  EXPECT_TRUE(seen.count(s.job.id));
  seen.clear();
  auto c = store.claim("w", 60000);
  ASSERT_TRUE(c);
  collect();
  EXPECT_TRUE(seen.count(s.job.id)) << "the claim is announced";
  JobChanges quiet = store.wait_job_changes(50);
  EXPECT_TRUE(quiet.ids.empty() && !quiet.everything) << "nothing changed: nothing announced";
  EXPECT_FALSE(store.wait_for_queued(50));
}

INSTANTIATE_TEST_SUITE_P(Stores, JobStoreTest, ::testing::Values("sqlite", "postgresql"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace stipple::queue
