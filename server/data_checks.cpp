#include "data_checks.h"

#include <cstdio>
#include <string>

#include "errors/errors.h"
#include "common/data_dir.h"

namespace stipple::server {

void refuse_orphan_jobs(queue::JobStore& store, const std::filesystem::path& data_dir,
                        bool quarantine) {
  const auto jobs = data_dir / "jobs";
  std::vector<std::string> orphans = queue::find_orphan_jobs(store, jobs);
  if (orphans.empty()) return;
  if (!quarantine) {
    throw InvalidInput("data folder " + data_dir.string() + " holds " +
                       std::to_string(orphans.size()) +
                       " job folders its job store does not know (was the database deleted or "
                       "replaced?); restore the database, or start with --quarantine-orphans to "
                       "move them to " + (data_dir / "orphaned").string() + " and go on");
  }
  int n = queue::quarantine_orphan_jobs(orphans, jobs, data_dir / "orphaned");
  std::fprintf(stderr, "stipple-server: moved %d orphan job folders to %s\n", n,
               (data_dir / "orphaned").c_str());
}

}  // namespace stipple::server
