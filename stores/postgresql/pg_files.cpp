#include "postgresql/pg_files.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <system_error>

#include "errors/errors.h"
#include "postgresql/pg_conn.h"
#include "queue/content_hash.h"

namespace stipple::queue::pg {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void io_error(const std::string& what, const fs::path& p) {
  throw Internal("job store: cannot " + what + " " + p.filename().string() + ": " +
                 std::strerror(errno));
}

// A file descriptor closed on every path out.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

// Reads up to `size` bytes (fewer only at the end of the file).
size_t read_full(int fd, char* buf, size_t size, const fs::path& p) {
  size_t got = 0;
  while (got < size) {
    ssize_t n = ::read(fd, buf + got, size - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) io_error("read", p);
    if (n == 0) break;
    got += size_t(n);
  }
  return got;
}

void write_full(int fd, std::string_view bytes, const fs::path& p) {
  size_t off = 0;
  while (off < bytes.size()) {
    ssize_t n = ::write(fd, bytes.data() + off, bytes.size() - off);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) io_error("write", p);
    off += size_t(n);
  }
}

int64_t unix_ms_now() {
  using namespace std::chrono;
  return duration_cast<milliseconds>(system_clock::now().time_since_epoch()).count();
}

int64_t mtime_ms(const fs::path& p, std::error_code& ec) {
  auto t = fs::last_write_time(p, ec);
  auto sys = fs::file_time_type::clock::to_sys(t);
  return std::chrono::duration_cast<std::chrono::milliseconds>(sys.time_since_epoch()).count();
}

struct CachedCopy {
  fs::path path;
  uint64_t size = 0;
  int64_t used_ms = 0;
};

// The copies under one job folder: its input (unless an attempt runs here) and its results.
void collect_copies(const fs::path& job_dir, std::vector<CachedCopy>& out) {
  std::error_code ec;
  bool running_here = false;
  std::vector<fs::path> inputs;
  for (const auto& e : fs::directory_iterator(job_dir, ec)) {
    std::string name = e.path().filename().string();
    if (name.starts_with("attempt-")) running_here = true;
    if (name.starts_with("input.") && e.is_regular_file(ec)) inputs.push_back(e.path());
  }
  if (!running_here) {
    for (const auto& p : inputs) out.push_back({p, fs::file_size(p, ec), mtime_ms(p, ec)});
  }
  for (const auto& e : fs::recursive_directory_iterator(job_dir / "result", ec)) {
    if (!e.is_regular_file(ec) || e.path().extension() == ".tmp") continue;
    out.push_back({e.path(), e.file_size(ec), mtime_ms(e.path(), ec)});
  }
}

}  // namespace

void store_file(Connection& db, const std::string& job_id, const std::string& name,
                const fs::path& path) {
  Fd in{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (in.fd < 0) io_error("open", path);
  delete_files(db, job_id, name);
  std::vector<char> buf(kChunkBytes);
  int64_t size = 0;
  int chunks = 0;
  for (;;) {
    size_t n = read_full(in.fd, buf.data(), buf.size(), path);
    if (n == 0 && chunks > 0) break;
    db.exec("INSERT INTO job_file_chunks(job_id, name, n, data) VALUES($1, $2, $3, $4)",
            {job_id, name, chunks, Param::bytes(buf.data(), n)});
    size += int64_t(n);
    ++chunks;
    if (n < buf.size()) break;
  }
  db.exec("INSERT INTO job_files(job_id, name, size, chunks) VALUES($1, $2, $3, $4)",
          {job_id, name, size, chunks});
}

bool fetch_file(Connection& db, const std::string& job_id, const std::string& name,
                const fs::path& dest) {
  Result meta =
      db.exec("SELECT size, chunks FROM job_files WHERE job_id = $1 AND name = $2", {job_id, name});
  if (meta.rows() == 0) return false;
  const int64_t size = meta.i64(0, 0);
  const int chunks = int(meta.i64(0, 1));
  std::error_code ec;
  fs::create_directories(dest.parent_path(), ec);
  fs::path tmp = dest.parent_path() / (".fetch-" + random_id().substr(0, 12) + ".tmp");
  Fd out{::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644)};
  if (out.fd < 0) io_error("create", tmp);
  try {
    int64_t got = 0;
    for (int n = 0; n < chunks; ++n) {
      Result r = db.exec(
          "SELECT data FROM job_file_chunks WHERE job_id = $1 AND name = $2 AND "
          "n = $3",
          {job_id, name, n}, Format::Binary);
      if (r.rows() == 0) throw Internal("job store: a chunk of " + name + " is missing");
      write_full(out.fd, r.bytes(0, 0), tmp);
      got += int64_t(r.bytes(0, 0).size());
    }
    if (got != size) throw Internal("job store: " + name + " has the wrong size in the database");
    if (::fsync(out.fd) != 0) io_error("sync", tmp);
    fs::rename(tmp, dest, ec);
    if (ec) throw Internal("job store: cannot place " + name + ": " + ec.message());
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  return true;
}

std::vector<std::string> list_files(Connection& db, const std::string& job_id,
                                    const std::string& prefix) {
  Result r = db.exec(
      "SELECT name FROM job_files WHERE job_id = $1 AND starts_with(name, $2) "
      "ORDER BY name",
      {job_id, prefix});
  std::vector<std::string> out;
  out.reserve(size_t(r.rows()));
  for (int i = 0; i < r.rows(); ++i) out.push_back(r.text(i, 0));
  return out;
}

void delete_files(Connection& db, const std::string& job_id, const std::string& prefix) {
  db.exec("DELETE FROM job_file_chunks WHERE job_id = $1 AND starts_with(name, $2)",
          {job_id, prefix});
  db.exec("DELETE FROM job_files WHERE job_id = $1 AND starts_with(name, $2)", {job_id, prefix});
}

void FileCache::touch(const fs::path& p) {
  std::error_code ec;
  fs::last_write_time(p, fs::file_time_type::clock::now(), ec);
}

void FileCache::added(uint64_t bytes) {
  {
    std::lock_guard lock(mu_);
    total_ += bytes;
    if (scanned_ && total_ <= max_) return;
  }
  trim();
}

uint64_t FileCache::trim() {
  std::lock_guard lock(mu_);
  std::vector<CachedCopy> copies;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(jobs_, ec)) {
    if (is_valid_id(e.path().filename().string())) collect_copies(e.path(), copies);
  }
  uint64_t total = 0;
  for (const auto& c : copies) total += c.size;
  std::sort(copies.begin(), copies.end(),
            [](const CachedCopy& a, const CachedCopy& b) { return a.used_ms < b.used_ms; });
  const int64_t keep_after = unix_ms_now() - grace_ms_;
  for (const auto& c : copies) {
    if (total <= max_ || c.used_ms >= keep_after) break;
    if (fs::remove(c.path, ec)) total -= c.size;
  }
  total_ = total;
  scanned_ = true;
  return total;
}

}  // namespace stipple::queue::pg
