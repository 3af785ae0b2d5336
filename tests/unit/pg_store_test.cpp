// What only the PostgreSQL store has: versioned migrations applied under an advisory lock, so
// servers starting together are safe, and a refusal of a schema newer than the program.
#include "postgresql/pg_store.h"

#include <gtest/gtest.h>
#include <libpq-fe.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

#include "errors/errors.h"
#include "pg_test_server.h"
#include "queue/content_hash.h"
#include "store_test_fixture.h"

namespace stipple::queue {
namespace {

namespace fs = std::filesystem;

class PgStoreTest : public test::PgDatabaseTest {
 protected:
  PgStoreTest() : PgDatabaseTest("pg_store_test") {}
  // The single value of `sql` on the test database.
  std::string query(const std::string& sql) {
    PGconn* c = PQconnectdb(url_.c_str());
    PGresult* r = PQexec(c, sql.c_str());
    std::string v = PQntuples(r) > 0 ? PQgetvalue(r, 0, 0) : "";
    PQclear(r);
    PQfinish(c);
    return v;
  }
};

TEST_F(PgStoreTest, ServersStartingTogetherApplyEachMigrationOnce) {
  std::vector<std::thread> servers;
  std::atomic<int> failures{0};
  for (int i = 0; i < 6; ++i) {
    servers.emplace_back([&] {
      try {
        PgStore store(url_, dir_);
      } catch (const std::exception&) {
        ++failures;
      }
    });
  }
  for (auto& t : servers) t.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(query("SELECT COUNT(*) FROM schema_migrations"), "4");
  EXPECT_EQ(query("SELECT MAX(version) FROM schema_migrations"), "4");
}

TEST_F(PgStoreTest, SchemaFromANewerProgramIsRefused) {
  { PgStore store(url_, dir_); }
  query("INSERT INTO schema_migrations(version, applied_ms) VALUES(99, 0)");
  EXPECT_THROW(PgStore(url_, dir_), Internal);
}

TEST_F(PgStoreTest, WorkersOfEveryHostAreSeenWithTheirJobAndHeartbeatAge) {
  int64_t clock = 1'000'000;
  PgStoreParams p;
  p.now_ms = [&] { return clock; };
  PgStore api(url_, dir_ / "api", p), worker(url_, dir_ / "worker", p);
  fs::path staged = api.tmp_dir() / "upload";
  { std::ofstream(staged) << "v 0 0 0\n"; }
  NewJob nj{"obj", "{}", "key", "", staged};
  std::string id = api.submit(nj).job.id;
  worker.claim("idle-one", 60000);  // finds the job
  worker.claim("idle-two", 60000);  // finds none
  clock += 1500;
  ASSERT_TRUE(worker.heartbeat(id, 1, 60000, "load", 0.5));
  clock += 500;
  std::vector<WorkerSeen> seen = api.seen_workers(60000);
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0].id, "idle-one");
  EXPECT_EQ(seen[0].job_id, id);
  EXPECT_EQ(seen[0].age_ms, 500);
  EXPECT_EQ(seen[1].id, "idle-two");
  EXPECT_EQ(seen[1].job_id, "");
  EXPECT_EQ(seen[1].age_ms, 2000);
  EXPECT_TRUE(api.seen_workers(1000).size() == 1u) << "only those heard from within the window";
}

TEST_F(PgStoreTest, UnreachableServerIsAClearError) {
  try {
    PgStore store("postgresql://stipple@127.0.0.1:1/none?connect_timeout=2", dir_);
    ADD_FAILURE() << "connected to nothing";
  } catch (const Internal& e) {
    EXPECT_NE(std::string(e.what()).find("cannot connect to PostgreSQL"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace stipple::queue
