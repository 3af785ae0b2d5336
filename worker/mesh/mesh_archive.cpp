#include "mesh/mesh_archive.h"

#include <stdlib.h>
#include <sys/stat.h>
#include <zip.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <system_error>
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

bool is_model_name(const std::string& name) {
  std::string ext = fs::path(name).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  if (ext.size() < 2) return false;
  const std::string_view format = std::string_view(ext).substr(1);
  return mesh_format_named(format).has_value() || is_scene_format(format);
}

// The model among the archive's file names: the only one in the top-most folder holding any; ""
// and `problem` set when there is none or that folder holds several.
std::string pick_model(const std::vector<std::string>& files, std::string& problem) {
  std::vector<std::string> models;
  for (const std::string& f : files)
    if (is_model_name(f)) models.push_back(f);
  if (models.empty()) {
    problem = "holds no mesh (an obj, ply, stl, off, gltf or glb file)";
    return {};
  }
  auto depth = [](const std::string& s) { return std::count(s.begin(), s.end(), '/'); };
  const auto top = depth(*std::min_element(models.begin(), models.end(),
                                           [&](auto& a, auto& b) { return depth(a) < depth(b); }));
  std::vector<std::string> at_top;
  for (const auto& m : models)
    if (depth(m) == top) at_top.push_back(m);
  if (at_top.size() > 1) {
    problem = "holds " + std::to_string(at_top.size()) + " meshes in one folder ('" +
              excerpt(at_top[0], 60) + "', '" + excerpt(at_top[1], 60) + "'): which one is meant?";
    return {};
  }
  return at_top[0];
}

// A private temporary folder, removed with everything in it when this goes out of scope.
class TempFolder {
 public:
  TempFolder() {
    std::string tmpl = (fs::temp_directory_path() / "stipple-zip-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw Internal("cannot create a temporary folder for a zip");
    path_ = tmpl;
  }
  ~TempFolder() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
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
    std::string problem;
    const std::string model = pick_model(files_, problem);
    if (model.empty()) refuse(problem);
    return dir_ / model;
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

std::string archive_model_name(const fs::path& archive) {
  int err = 0;
  std::unique_ptr<zip_t, ZipCloser> zip(zip_open(archive.c_str(), ZIP_RDONLY, &err));
  if (!zip) return {};
  const zip_int64_t n = zip_get_num_entries(zip.get(), 0);
  if (n < 0 || uint64_t(n) > ArchiveParams{}.max_entries) return {};
  std::vector<std::string> files;
  for (zip_uint64_t i = 0; i < zip_uint64_t(n); ++i) {
    const char* name = zip_get_name(zip.get(), i, 0);
    if (name && *name && std::string_view(name).back() != '/') files.emplace_back(name);
  }
  std::string problem;
  return pick_model(files, problem);
}

void with_extracted_model(const fs::path& archive, const ArchiveParams& params,
                          const std::function<void(const fs::path& model)>& fn) {
  TempFolder tmp;
  const fs::path model = extract_mesh_archive(archive, tmp.path(), params);
  try {
    fn(model);
  } catch (const InvalidInput& e) {
    // Name the archive and the entry, not our temporary folder.
    std::string m = e.what();
    const std::string dir = tmp.path().string() + "/";
    for (size_t at = m.find(dir); at != std::string::npos; at = m.find(dir))
      m.replace(at, dir.size(), "");
    throw InvalidInput(archive.string() + ": " + m);
  }
}

}  // namespace stipple::mesh_input
