#pragma once
// Real file-system faults for tests of disk-full and read-only handling: a small tmpfs mounted on
// a temporary folder (needs root or CAP_SYS_ADMIN; available() is false otherwise and the test
// skips), filled to the last byte on request; and the immutable attribute (chattr +i), which
// makes writes fail even for root.
#include <linux/fs.h>
#include <sys/ioctl.h>
#include <sys/mount.h>
#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace stipple::test {

class ScopedTmpfs {
 public:
  ScopedTmpfs(const std::filesystem::path& where, size_t bytes) : dir_(where) {
    std::filesystem::create_directories(dir_);
    std::string opts = "size=" + std::to_string(bytes);
    mounted_ = ::mount("tmpfs", dir_.c_str(), "tmpfs", 0, opts.c_str()) == 0;
  }
  ~ScopedTmpfs() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  ScopedTmpfs(const ScopedTmpfs&) = delete;
  ScopedTmpfs& operator=(const ScopedTmpfs&) = delete;

  bool available() const { return mounted_; }
  const std::filesystem::path& dir() const { return dir_; }
  // Writes a filler file until the file system refuses: ENOSPC for every later write.
  void fill() {
    std::FILE* f = std::fopen((dir_ / "filler").c_str(), "ab");
    if (!f) return;
    std::vector<char> block(4096, 'x');
    while (std::fwrite(block.data(), 1, block.size(), f) == block.size()) {
    }
    std::fclose(f);
    // The last partial block: byte by byte so nothing is left.
    int fd = ::open((dir_ / "filler").c_str(), O_WRONLY | O_APPEND);
    while (fd >= 0 && ::write(fd, "x", 1) == 1) {
    }
    if (fd >= 0) ::close(fd);
  }
  void unfill() { std::filesystem::remove(dir_ / "filler"); }

 private:
  std::filesystem::path dir_;
  bool mounted_ = false;
};

// Sets or clears the immutable attribute; false when the file system or privileges refuse.
inline bool set_immutable(const std::filesystem::path& p, bool on) {
  int fd = ::open(p.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return false;
  int flags = 0;
  bool ok = ::ioctl(fd, FS_IOC_GETFLAGS, &flags) == 0;
  if (ok) {
    flags = on ? (flags | FS_IMMUTABLE_FL) : (flags & ~FS_IMMUTABLE_FL);
    ok = ::ioctl(fd, FS_IOC_SETFLAGS, &flags) == 0;
  }
  ::close(fd);
  return ok;
}

}  // namespace stipple::test
