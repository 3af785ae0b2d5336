// Files in PostgreSQL (stores/postgresql/pg_files.h): hosts that share only the database URL
// (here: stores on different data folders) see each other's uploads and results, byte for
// byte; a fenced-out attempt publishes nothing; each host's cache stays within its bound.
#include "postgresql/pg_files.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include "pg_test_server.h"
#include "postgresql/pg_conn.h"
#include "postgresql/pg_store.h"
#include "queue/content_hash.h"
#include "store_test_fixture.h"

namespace stipple::queue {
namespace {

namespace fs = std::filesystem;

std::string read_all(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

// `n` pseudo-random bytes (fixed seed): chunk boundaries are not aligned to anything.
std::string random_bytes(size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (char& c : s) c = char(rng() & 0xff);
  return s;
}

class PgFilesTest : public test::PgDatabaseTest {
 protected:
  PgFilesTest() : PgDatabaseTest("pg_files_test") {}
  // A store as one host sees it: its own data folder, the shared database.
  std::unique_ptr<PgStore> host(const std::string& name, PgStoreParams p = {}) {
    if (!p.now_ms) p.now_ms = [this] { return clock_; };
    return std::make_unique<PgStore>(url_, dir_ / name, std::move(p));
  }
  NewJob staged(JobStore& store, const std::string& bytes) {
    fs::path p = store.tmp_dir() / ("upload-" + random_id());
    std::ofstream(p, std::ios::binary) << bytes;
    NewJob j;
    j.input_format = "obj";
    j.options_json = R"({"points":2000})";
    j.content_key = sha256_hex(bytes);
    j.staged_input = p;
    return j;
  }
  int64_t clock_ = 1'000'000;
};

TEST_F(PgFilesTest, UploadAndResultTravelBetweenHostsThroughTheDatabaseOnly) {
  auto api = host("api"), worker = host("worker"), other_api = host("other");
  const std::string mesh = random_bytes(3 * pg::kChunkBytes + 12345, 1);
  SubmitResult s = api->submit(staged(*api, mesh));
  auto job = worker->claim("w1", 60000);
  ASSERT_TRUE(job);
  EXPECT_EQ(read_all(worker->input_path(*job)), mesh) << "the worker host fetched the upload";
  EXPECT_TRUE(worker->input_path(*job).string().starts_with((dir_ / "worker").string()));

  fs::path out = worker->staging_dir(job->id, job->attempts);
  fs::create_directories(out);
  const std::string drc = random_bytes(pg::kChunkBytes + 1, 2);
  std::ofstream(out / "hierarchy.drc", std::ios::binary) << drc;
  std::ofstream(out / "stats.json") << "{}";
  ASSERT_TRUE(worker->complete(job->id, job->attempts, R"({"files":{}})"));

  fs::path served = other_api->result_file(s.job.id, "hierarchy.drc");
  EXPECT_TRUE(served.string().starts_with((dir_ / "other").string()));
  EXPECT_EQ(read_all(served), drc);
  EXPECT_EQ(read_all(other_api->result_dir(s.job.id) / "stats.json"), "{}");
  EXPECT_FALSE(fs::exists(other_api->result_file(s.job.id, "mesh.drc")));

  EXPECT_EQ(other_api->cancel_or_delete(s.job.id), RemoveOutcome::Deleted);
  auto fresh = host("fresh");
  EXPECT_FALSE(fs::exists(fresh->result_file(s.job.id, "hierarchy.drc")))
      << "deleting a job deletes its stored files";
}

TEST_F(PgFilesTest, CachedCopiesOfJobsDeletedThroughAnotherHostAreDroppedAtStart) {
  std::string id;
  {
    auto a = host("a"), b = host("b");
    id = a->submit(staged(*a, "v 0 0 0\n")).job.id;
    auto job = b->claim("w", 60000);
    ASSERT_TRUE(job);
    b->input_path(*job);  // host b caches the upload
    ASSERT_TRUE(fs::exists(dir_ / "b" / "jobs" / id));
    EXPECT_EQ(a->cancel_or_delete(id), RemoveOutcome::Canceled);
    EXPECT_EQ(a->cancel_or_delete(id), RemoveOutcome::Deleted);
  }
  auto b = host("b");  // restarted: no refusal, the stale copy goes
  EXPECT_FALSE(fs::exists(dir_ / "b" / "jobs" / id));
}

TEST_F(PgFilesTest, EmptyUploadRoundTrips) {
  auto api = host("api"), worker = host("worker");
  api->submit(staged(*api, ""));
  auto job = worker->claim("w1", 60000);
  ASSERT_TRUE(job);
  fs::path in = worker->input_path(*job);
  EXPECT_TRUE(fs::exists(in));
  EXPECT_EQ(fs::file_size(in), 0u);
}

TEST_F(PgFilesTest, AFencedOutAttemptPublishesNoFile) {
  auto api = host("api"), slow = host("slow"), fast = host("fast");
  SubmitResult s = api->submit(staged(*api, "v 0 0 0\n"));
  auto first = slow->claim("slow", 1000);
  ASSERT_TRUE(first);
  clock_ += 5000;  // the slow worker's lease ran out
  auto second = fast->claim("fast", 60000);
  ASSERT_TRUE(second);
  ASSERT_EQ(second->attempts, first->attempts + 1);

  fs::path late = slow->staging_dir(s.job.id, first->attempts);
  fs::create_directories(late);
  std::ofstream(late / "hierarchy.drc") << "late";
  EXPECT_FALSE(slow->complete(s.job.id, first->attempts, "{}"));
  EXPECT_FALSE(fs::exists(api->result_file(s.job.id, "hierarchy.drc")))
      << "the late attempt's file must not reach the database";

  fs::path out = fast->staging_dir(s.job.id, second->attempts);
  fs::create_directories(out);
  std::ofstream(out / "hierarchy.drc") << "winner";
  EXPECT_TRUE(fast->complete(s.job.id, second->attempts, "{}"));
  EXPECT_EQ(read_all(api->result_file(s.job.id, "hierarchy.drc")), "winner");
}

TEST_F(PgFilesTest, CacheStaysWithinItsBoundAndRefetchesEvictedFiles) {
  PgStoreParams small;
  small.cache_bytes = 3 * 1000;
  auto api = host("api");
  std::vector<std::string> ids;
  for (int i = 0; i < 6; ++i)
    ids.push_back(api->submit(staged(*api, random_bytes(1000, 10 + i))).job.id);
  // A reader host with a 3 KB cache and no grace period.
  pg::FileCache cache(dir_ / "api" / "jobs", 3 * 1000, 0);
  EXPECT_LE(cache.trim(), 3000u);
  int present = 0;
  for (const auto& id : ids) present += fs::exists(dir_ / "api" / "jobs" / id / "input.obj");
  EXPECT_EQ(present, 3);
  auto reader = host("reader", small);
  for (const auto& id : ids) {
    auto job = reader->get(id);
    ASSERT_TRUE(job);
    EXPECT_EQ(fs::file_size(reader->input_path(*job)), 1000u) << "refetched after eviction";
  }
}

TEST_F(PgFilesTest, AnnouncementsReachOtherHostsWithoutPolling) {
  auto api = host("api"), worker = host("worker");
  worker->wait_for_queued(0);  // connects its listener
  api->wait_job_changes(0);
  SubmitResult s = api->submit(staged(*api, "v 0 0 0\n"));
  EXPECT_TRUE(worker->wait_for_queued(10000)) << "NOTIFY from another connection wakes it";
  auto job = worker->claim("w", 60000);
  ASSERT_TRUE(job);
  ASSERT_TRUE(worker->heartbeat(job->id, job->attempts, 60000, "load", 0.5));
  std::set<std::string> seen;
  for (int i = 0; i < 3 && !seen.count(s.job.id); ++i) {
    JobChanges c = api->wait_job_changes(10000);
    seen.insert(c.ids.begin(), c.ids.end());
  }
  EXPECT_TRUE(seen.count(s.job.id)) << "the API host hears of the worker's writes";
}

TEST_F(PgFilesTest, StoreAndFetchStreamOneChunkAtATime) {
  pg::Connection db(url_);
  host("init");  // migrations
  fs::create_directories(dir_);
  const std::string bytes = random_bytes(2 * pg::kChunkBytes, 3);  // exactly two chunks
  std::ofstream(dir_ / "src", std::ios::binary) << bytes;
  pg::Txn t(db);
  pg::store_file(db, random_id(), "input.obj", dir_ / "src");
  t.commit();
  auto r = db.exec("SELECT COUNT(*), MAX(octet_length(data)) FROM job_file_chunks");
  EXPECT_EQ(r.i64(0, 0), 2);
  EXPECT_EQ(r.i64(0, 1), int64_t(pg::kChunkBytes));
  auto name = db.exec("SELECT job_id FROM job_files").text(0, 0);
  ASSERT_TRUE(pg::fetch_file(db, name, "input.obj", dir_ / "copy"));
  EXPECT_EQ(read_all(dir_ / "copy"), bytes);
  EXPECT_FALSE(pg::fetch_file(db, name, "input.ply", dir_ / "none"));
}

}  // namespace
}  // namespace stipple::queue
