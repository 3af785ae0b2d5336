#include "upload_bundle.h"

#include <zip.h>

#include <cctype>
#include <memory>
#include <system_error>

#include "errors/errors.h"
#include "queue/content_hash.h"

namespace stipple::server {

namespace fs = std::filesystem;

UploadBundle::UploadBundle(const fs::path& tmp_dir, uint64_t max_bytes, size_t max_files)
    : dir_(tmp_dir / ("files-" + queue::random_id())), max_(max_bytes), max_files_(max_files) {}

UploadBundle::~UploadBundle() {
  out_.close();
  std::error_code ec;
  fs::remove_all(dir_, ec);
}

std::string UploadBundle::begin(const std::string& filename) {
  out_.close();
  const std::string& n = filename;
  if (n.empty()) return "a 'files' part has no file name";
  if (n.size() > 255) return "a 'files' part's name is longer than 255 bytes";
  if (n.find('\\') != std::string::npos || n.find('\0') != std::string::npos)
    return "file name '" + n + "' has a backslash or NUL";
  if (n[0] == '/' || (n.size() >= 2 && n[1] == ':')) return "file name '" + n + "' is absolute";
  if (n.back() == '/') return "file name '" + n + "' names a folder";
  for (size_t i = 0; i <= n.size();) {
    const size_t j = std::min(n.find('/', i), n.size());
    if (j - i == 2 && n.compare(i, 2, "..") == 0)
      return "file name '" + n + "' leaves the upload ('..')";
    i = j + 1;
  }
  if (names_.size() >= max_files_)
    return "more than " + std::to_string(max_files_) + " 'files' parts";
  if (!names_.insert(n).second) return "file name '" + n + "' appears twice";
  const fs::path p = dir_ / n;
  std::error_code ec;
  fs::create_directories(p.parent_path(), ec);
  out_.open(p, std::ios::binary | std::ios::trunc);
  if (ec || !out_) throw Internal("cannot create an upload file in the data folder");
  return "";
}

bool UploadBundle::write(const char* data, size_t n) {
  size_ += n;
  if (size_ > max_) {
    too_large_ = true;
    return false;
  }
  out_.write(data, std::streamsize(n));
  return bool(out_);
}

void UploadBundle::pack(const fs::path& mesh, const std::string& mesh_name, const fs::path& out) {
  out_.close();
  if (names_.count(mesh_name))
    throw InvalidInput("a 'files' part has the mesh's own name '" + mesh_name + "'");
  int err = 0;
  zip_t* z = zip_open(out.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  if (!z) throw Internal("cannot create the upload archive");
  auto add = [&](const fs::path& file, const std::string& name) {
    zip_source_t* src = zip_source_file(z, file.c_str(), 0, -1);
    const zip_int64_t i = src ? zip_file_add(z, name.c_str(), src, ZIP_FL_ENC_UTF_8) : -1;
    if (i < 0) {
      if (src) zip_source_free(src);
      zip_discard(z);
      throw Internal("cannot add '" + name + "' to the upload archive");
    }
    zip_set_file_compression(z, zip_uint64_t(i), ZIP_CM_STORE, 0);
  };
  add(mesh, mesh_name);
  for (const std::string& n : names_) add(dir_ / n, n);
  if (zip_close(z) != 0) {
    zip_discard(z);
    throw Internal("cannot write the upload archive");
  }
}

std::string mesh_entry_name(const std::string& filename, const std::string& format) {
  std::string n = filename;
  const size_t slash = n.find_last_of("/\\");
  if (slash != std::string::npos) n = n.substr(slash + 1);
  if (n.empty() || n == "." || n == ".." || n.find('\0') != std::string::npos)
    return "mesh." + format;
  std::string ext = n.size() > format.size() ? n.substr(n.size() - format.size() - 1) : "";
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext == "." + format ? n : n + "." + format;
}

}  // namespace stipple::server
