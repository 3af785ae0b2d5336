#pragma once
// The extra multipart parts `files` of POST /v1/jobs (issue 11): a mesh's MTL and textures sent
// beside it. Each part is streamed to a private folder under the data directory with its name
// checked; at submit the mesh and the files are packed into one zip (stored, not compressed), the
// job's input (format "zip"), which the worker unpacks by the archive rules. The server never
// parses them.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

namespace stipple::server {

class UploadBundle {
 public:
  UploadBundle(const std::filesystem::path& tmp_dir, uint64_t max_bytes, size_t max_files = 256);
  ~UploadBundle();  // removes the folder and everything in it
  UploadBundle(const UploadBundle&) = delete;
  UploadBundle& operator=(const UploadBundle&) = delete;

  // Starts the next `files` part named `filename` (the client's name: a relative path of at most
  // 255 bytes). Returns "" or the problem: no name, an absolute name, a `..` component, a
  // backslash or NUL, a duplicate, more than max_files parts.
  std::string begin(const std::string& filename);
  // Appends to the current part; false once all parts together exceed max_bytes.
  bool write(const char* data, size_t n);
  bool empty() const { return names_.empty(); }
  bool too_large() const { return too_large_; }

  // Packs `mesh` (named `mesh_name` in the archive) and the parts into the zip file `out`.
  // Throws InvalidInput when the mesh's name collides with a part's, Internal on I/O failure.
  void pack(const std::filesystem::path& mesh, const std::string& mesh_name,
            const std::filesystem::path& out);

 private:
  std::filesystem::path dir_;
  uint64_t max_, size_ = 0;
  size_t max_files_;
  bool too_large_ = false;
  std::set<std::string> names_;
  std::ofstream out_;
};

// The file name a client gave for the mesh part, reduced to its last path component (browsers
// send only that; curl may send more), or "mesh.<format>" when it has none.
std::string mesh_entry_name(const std::string& filename, const std::string& format);

}  // namespace stipple::server
