#include "upload_checks.h"

#include <algorithm>
#include <cctype>
#include <cstring>

#include "errors/errors.h"
#include "format/mesh_formats.h"

namespace stipple::server {
namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool is_known(std::string_view f) { return is_input_format(f); }

const std::string kUse = " (use " + std::string(kInputFormatNames) + ")";

std::string format_of_type(std::string type) {
  // Drop parameters such as "; charset=utf-8".
  if (auto semi = type.find(';'); semi != std::string::npos) type.resize(semi);
  while (!type.empty() && type.back() == ' ') type.pop_back();
  if (type == "model/obj" || type == "text/x-obj" || type == "application/x-tgif") return "obj";
  if (type == "model/stl" || type == "model/x.stl-binary" || type == "model/x.stl-ascii" ||
      type == "application/sla" || type == "application/vnd.ms-pki.stl") {
    return "stl";
  }
  if (type == "model/x-ply" || type == "application/ply" || type == "application/x-ply" ||
      type == "text/x-ply") {
    return "ply";
  }
  if (type == "model/x-off" || type == "application/x-off" || type == "text/x-off") return "off";
  if (type == "model/gltf+json") return "gltf";
  if (type == "model/gltf-binary") return "glb";
  if (type == "application/zip" || type == "application/x-zip-compressed") return "zip";
  return "";
}

// Types that say nothing about the format: fall through to the file name.
bool is_generic_type(const std::string& type) {
  return type.empty() || type.rfind("application/octet-stream", 0) == 0 ||
         type.rfind("text/plain", 0) == 0 || type.rfind("multipart/form-data", 0) == 0 ||
         type.rfind("application/x-www-form-urlencoded", 0) == 0;
}

// GLB: the 12-byte header (magic "glTF", version 2, the file's length); glTF JSON: text that opens
// an object. The worker's reader checks everything else (proto/scene-format.md).
void check_gltf_magic(std::string_view format, std::string_view head, uint64_t size) {
  if (format == "glb") {
    if (size < 20 || head.size() < 20 || !head.starts_with("glTF")) {
      throw InvalidInput("not a GLB file: it does not start with the 'glTF' magic and header");
    }
    uint32_t version = 0, length = 0;
    std::memcpy(&version, head.data() + 4, 4);
    std::memcpy(&length, head.data() + 8, 4);
    if (version != 2) {
      throw InvalidInput("GLB version " + std::to_string(version) + " is not supported (only 2)");
    }
    if (length != size) {
      throw InvalidInput("GLB header declares " + std::to_string(length) +
                         " bytes but the file has " + std::to_string(size) + " bytes");
    }
    return;
  }
  if (head.find('\0') != std::string_view::npos) {
    throw InvalidInput("not a glTF JSON file: it contains binary (NUL) bytes");
  }
  size_t i = head.starts_with("\xEF\xBB\xBF") ? 3 : 0;  // a UTF-8 byte order mark
  while (i < head.size() && std::isspace(static_cast<unsigned char>(head[i]))) ++i;
  if (i >= head.size() || head[i] != '{') {
    throw InvalidInput("not a glTF JSON file: it does not start with '{'");
  }
}

}  // namespace

std::string detect_format(std::string_view query_format, std::string_view content_type,
                          std::string_view filename) {
  if (!query_format.empty()) {
    std::string f = lower(query_format);
    if (!is_known(f)) {
      throw Unsupported("format '" + std::string(query_format) + "' is not supported" + kUse);
    }
    return f;
  }
  std::string type = lower(content_type);
  if (!is_generic_type(type)) {
    std::string f = format_of_type(type);
    if (f.empty()) {
      throw Unsupported("Content-Type '" + std::string(content_type) +
                        "' is not a supported mesh format" + kUse);
    }
    return f;
  }
  if (auto dot = filename.rfind('.'); dot != std::string_view::npos) {
    std::string ext = lower(filename.substr(dot + 1));
    if (is_known(ext)) return ext;
    throw Unsupported("file extension '." + ext + "' is not a supported mesh format" + kUse);
  }
  throw Unsupported(
      "cannot tell the mesh format: give ?format=obj|ply|stl|off|gltf|glb, a model/* Content-Type "
      "or a "
      "file name with its extension");
}

void check_mesh_magic(std::string_view format, std::string_view head, uint64_t size) {
  if (size == 0) throw InvalidInput("the uploaded mesh is empty");
  if (format == "ply") {
    if (!(head.starts_with("ply\n") || head.starts_with("ply\r\n"))) {
      throw InvalidInput("not a PLY file: it does not start with the 'ply' magic line");
    }
    return;
  }
  if (format == "off") {
    size_t i = 0;
    // Leading blank space and '#' comment lines are allowed before the keyword.
    while (i < head.size()) {
      if (std::isspace(static_cast<unsigned char>(head[i]))) {
        ++i;
      } else if (head[i] == '#') {
        while (i < head.size() && head[i] != '\n') ++i;
      } else {
        break;
      }
    }
    size_t j = i;
    while (j < head.size() && std::isalnum(static_cast<unsigned char>(head[j]))) ++j;
    std::string_view word = head.substr(i, j - i);
    if (!word.ends_with("OFF")) {
      throw InvalidInput("not an OFF file: it does not start with the 'OFF' keyword");
    }
    return;
  }
  bool has_nul = head.find('\0') != std::string_view::npos;
  if (format == "stl") {
    if (head.starts_with("solid") && !has_nul) return;  // ASCII STL
    if (size < 84 || head.size() < 84) {
      throw InvalidInput("not an STL file: binary STL needs an 84-byte header, got " +
                         std::to_string(size) + " bytes");
    }
    uint32_t n = 0;
    std::memcpy(&n, head.data() + 80, 4);  // little endian on every platform we build for
    uint64_t need = binary_stl_size(n);
    if (n == 0) throw InvalidInput("binary STL declares 0 triangles");
    if (size != need) {  // the loader's rule: any other size is not a binary STL
      throw InvalidInput("binary STL declares " + std::to_string(n) + " triangles (" +
                         std::to_string(need) + " bytes) but the file has " + std::to_string(size) +
                         " bytes");
    }
    return;
  }
  if (format == "obj") {
    if (has_nul) throw InvalidInput("not an OBJ file: it contains binary (NUL) bytes");
    return;
  }
  if (format == "glb" || format == "gltf") {
    check_gltf_magic(format, head, size);
    return;
  }
  if (format == "zip") {
    if (head.starts_with(std::string_view("PK\x05\x06", 4)))
      throw InvalidInput("the zip archive is empty");
    if (!head.starts_with(std::string_view("PK\x03\x04", 4)))
      throw InvalidInput("not a zip archive (no local file header at its start)");
    return;
  }
  throw Unsupported("format '" + std::string(format) + "' is not supported");
}

}  // namespace stipple::server
