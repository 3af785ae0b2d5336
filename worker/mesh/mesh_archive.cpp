#include "mesh/mesh_archive.h"

#include <sys/stat.h>
#include <zip.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "errors/errors.h"
#include "format/mesh_formats.h"
#include "mesh/mesh_prescan.h"

namespace stipple::mesh_input {
namespace {

namespace fs = std::filesystem;

struct ZipCloser {
  void operator()(zip_t* z) const { zip_discard(z); }
};
struct ZipFileCloser {
  void operator()(zip_file_t* f) const { zip_fclose(f); }
};

class Extractor {
 public:
  Extractor(const fs::path& archive, const fs::path& dir, const ArchiveParams& p)
      : archive_(archive), dir_(dir), p_(p) {}

  fs::path run() {
    int err = 0;
    zip_.reset(zip_open(archive_.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &err));
    if (!zip_) {
      zip_error_t ze;
      zip_error_init_with_code(&ze, err);
      const std::string why = zip_error_strerror(&ze);
      zip_error_fini(&ze);
      refuse("is not a readable zip archive (" + why + ")");
    }
    const zip_int64_t n = zip_get_num_entries(zip_.get(), 0);
    if (n < 0 || uint64_t(n) > p_.max_entries)
      refuse("holds " + std::to_string(n) + " entries, more than the limit of " +
             std::to_string(p_.max_entries));
    for (zip_uint64_t i = 0; i < zip_uint64_t(n); ++i) entry(i);
    return pick_mesh();
  }

 private:
  [[noreturn]] void refuse(const std::string& problem) const {
    throw InvalidInput(archive_.string() + ": " + problem);
  }

  // The entry's name as a relative path, or a refusal.
  std::string checked_name(const char* raw) {
    std::string name = raw ? raw : "";
    const std::string shown = "entry '" + excerpt(name, 120) + "' ";
    if (name.empty()) refuse("has an entry without a name");
    if (name.find('\\') != std::string::npos || name.find('\0') != std::string::npos)
      refuse(shown + "has a backslash or NUL in its name");
    if (name[0] == '/' || (name.size() >= 2 && name[1] == ':'))
      refuse(shown + "has an absolute path");
    size_t i = 0;
    while (i <= name.size()) {
      const size_t j = std::min(name.find('/', i), name.size());
      if (name.compare(i, j - i, "..") == 0 && j - i == 2)
        refuse(shown + "leaves the archive's folder ('..')");
      i = j + 1;
    }
    if (!names_.insert(name).second) refuse(shown + "appears twice");
    return name;
  }

  void entry(zip_uint64_t i) {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(zip_.get(), i, 0, &st) != 0) refuse("has an unreadable entry");
    const std::string name = checked_name(st.name);
    zip_uint8_t opsys = 0;
    zip_uint32_t attr = 0;
    if (zip_file_get_external_attributes(zip_.get(), i, 0, &opsys, &attr) == 0 &&
        opsys == ZIP_OPSYS_UNIX && ((attr >> 16) & S_IFMT) == S_IFLNK)
      refuse("entry '" + excerpt(name, 120) + "' is a symbolic link");
    if ((st.valid & ZIP_STAT_ENCRYPTION_METHOD) && st.encryption_method != ZIP_EM_NONE)
      refuse("entry '" + excerpt(name, 120) + "' is encrypted");
    const fs::path target = dir_ / name;
    if (name.back() == '/') {
      fs::create_directories(target);
      return;
    }
    fs::create_directories(target.parent_path());
    copy_out(i, name, st, target);
    files_.push_back(name);
  }

  // Decompresses entry i to `target`, counting the bytes as they come.
  void copy_out(zip_uint64_t i, const std::string& name, const zip_stat_t& st,
                const fs::path& target) {
    std::unique_ptr<zip_file_t, ZipFileCloser> f(zip_fopen_index(zip_.get(), i, 0));
    if (!f) refuse("entry '" + excerpt(name, 120) + "' cannot be read");
    std::ofstream out(target, std::ios::binary | std::ios::trunc);
    const uint64_t compressed = (st.valid & ZIP_STAT_COMP_SIZE) ? st.comp_size : 0;
    std::vector<char> buf(1 << 16);
    uint64_t got = 0;
    for (;;) {
      const zip_int64_t r = zip_fread(f.get(), buf.data(), buf.size());
      if (r < 0) refuse("entry '" + excerpt(name, 120) + "' is corrupt");
      if (r == 0) break;
      got += uint64_t(r);
      total_ += uint64_t(r);
      if (total_ > p_.max_total_bytes)
        refuse("unpacks to more than " + std::to_string(p_.max_total_bytes) + " bytes");
      if (got > p_.max_ratio_floor && got > p_.max_ratio * std::max<uint64_t>(compressed, 1))
        refuse("entry '" + excerpt(name, 120) + "' expands more than " +
               std::to_string(p_.max_ratio) + " times (a zip bomb?)");
      out.write(buf.data(), std::streamsize(r));
    }
    if (!out) throw Internal(target.string() + ": cannot write an extracted file");
  }

  fs::path pick_mesh() const {
    std::vector<std::string> meshes;
    for (const std::string& f : files_) {
      std::string ext = fs::path(f).extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(),
                     [](unsigned char c) { return char(std::tolower(c)); });
      if (ext.size() > 1 && mesh_format_named(std::string_view(ext).substr(1))) meshes.push_back(f);
    }
    if (meshes.empty()) refuse("holds no mesh (" + std::string(kMeshFormatNames) + " file)");
    auto depth = [](const std::string& s) { return std::count(s.begin(), s.end(), '/'); };
    const auto top = depth(*std::min_element(
        meshes.begin(), meshes.end(), [&](auto& a, auto& b) { return depth(a) < depth(b); }));
    std::vector<std::string> at_top;
    for (const auto& m : meshes)
      if (depth(m) == top) at_top.push_back(m);
    if (at_top.size() > 1)
      refuse("holds " + std::to_string(at_top.size()) + " meshes in one folder ('" +
             excerpt(at_top[0], 60) + "', '" + excerpt(at_top[1], 60) + "'): which one is meant?");
    return dir_ / at_top[0];
  }

  const fs::path& archive_;
  const fs::path& dir_;
  const ArchiveParams& p_;
  std::unique_ptr<zip_t, ZipCloser> zip_;
  std::set<std::string> names_;
  std::vector<std::string> files_;
  uint64_t total_ = 0;
};

}  // namespace

fs::path extract_mesh_archive(const fs::path& archive, const fs::path& dir,
                              const ArchiveParams& params) {
  return Extractor(archive, dir, params).run();
}

}  // namespace stipple::mesh_input
