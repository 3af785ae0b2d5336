// The glTF container as untrusted bytes: GLB chunks, JSON size and nesting, buffer URIs and image
// buffer views are checked here before tinygltf parses anything, and tinygltf's own file access is
// replaced by callbacks that open nothing.
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "mesh/asset_path.h"
#include "scene/gltf_internal.h"

namespace stipple::gltf_detail {
namespace {

constexpr uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;
constexpr uint32_t kChunkBin = 0x004E4942;
constexpr const char* kDracoExtension = "KHR_draco_mesh_compression";

uint32_t read_u32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;  // GLB is little-endian, as is every machine we build for
}

// A URI as it may appear in a one-line message: printable, at most 120 characters.
std::string printable(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, 120)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  if (s.size() > 120) out += "...";
  return out;
}

// Byte scan for the deepest nesting of [ and { outside strings; nlohmann's parser would build the
// whole tree first, and tinygltf walks it recursively.
void check_depth(std::string_view json, int max_depth, std::string_view name) {
  int depth = 0;
  bool in_string = false, escaped = false;
  for (char c : json) {
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > max_depth)
        fail(name, "JSON nested deeper than " + std::to_string(max_depth) + " levels");
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

struct GlbChunks {
  std::string_view json;
  uint64_t bin_size = 0;
};

GlbChunks split_glb(std::span<const uint8_t> b, std::string_view name) {
  if (b.size() < 20) fail(name, "GLB shorter than its 20-byte header");
  if (read_u32(&b[4]) != 2)
    fail(name, "GLB version " + std::to_string(read_u32(&b[4])) + ", not 2");
  const uint64_t length = read_u32(&b[8]);
  if (length != b.size())
    fail(name, "GLB header length " + std::to_string(length) + " differs from the file size " +
                   std::to_string(b.size()));
  const uint64_t json_length = read_u32(&b[12]);
  if (read_u32(&b[16]) != kChunkJson) fail(name, "GLB first chunk is not JSON");
  if (json_length == 0 || json_length > length - 20 || json_length % 4 != 0)
    fail(name, "GLB JSON chunk length " + std::to_string(json_length) +
                   " does not fit the file of " + std::to_string(length) + " bytes");
  GlbChunks chunks;
  chunks.json = {reinterpret_cast<const char*>(&b[20]), size_t(json_length)};
  const uint64_t bin_at = 20 + json_length;
  if (bin_at == length) return chunks;
  if (length - bin_at < 8) fail(name, "GLB has a truncated second chunk header");
  const uint64_t bin_length = read_u32(&b[bin_at]);
  if (read_u32(&b[bin_at + 4]) != kChunkBin) fail(name, "GLB second chunk is not BIN");
  if (bin_length > length - bin_at - 8 || bin_length % 4 != 0)
    fail(name, "GLB BIN chunk length " + std::to_string(bin_length) + " does not fit the file of " +
                   std::to_string(length) + " bytes");
  chunks.bin_size = bin_length;
  return chunks;
}

uint64_t uint_member(const nlohmann::json& o, const char* key) {
  auto it = o.find(key);
  return (it != o.end() && it->is_number_unsigned()) ? it->get<uint64_t>() : 0;
}

// The buffer files tinygltf may open (its file callbacks below), by the name it asks for.
struct BufferFiles {
  std::map<std::string, std::filesystem::path> paths;
  uint64_t max_bytes = 0;  // of one file
};

// External buffer files (a `.gltf` with its `.bin` beside it, as exporters write it, in a zip
// upload): each URI is resolved in asset_dir by the map_Kd rules (mesh/asset_path.h: nothing
// absolute, no `..`, no symbolic link, `%20` decoded) and replaced in the JSON by a plain token,
// so tinygltf, which decodes URIs its own way, opens exactly these files and nothing else. Without
// an asset_dir (bytes only) they are refused. Returns whether the JSON changed.
bool resolve_buffer_files(nlohmann::json& doc, std::string_view name, const GltfReadParams& params,
                          BufferFiles& files) {
  bool changed = false;
  auto buffers = doc.find("buffers");
  if (buffers == doc.end() || !buffers->is_array()) return false;
  for (size_t i = 0; i < buffers->size(); ++i) {
    nlohmann::json& b = (*buffers)[i];
    if (!b.is_object()) fail(name, "buffer " + std::to_string(i) + " is not an object");
    auto uri = b.find("uri");
    if (uri == b.end()) continue;
    const std::string s = uri->is_string() ? uri->get<std::string>() : std::string("?");
    if (s.rfind("data:", 0) == 0) continue;
    if (params.asset_dir.empty())
      fail(name, "buffer " + std::to_string(i) + " names the external URI '" + printable(s) +
                     "'; only data: URIs and the GLB BIN chunk are read here");
    const std::string token = "stipple-buffer-" + std::to_string(i);
    files.paths[token] = mesh_input::resolve_asset(
        params.asset_dir, percent_decoded(s), "buffer " + std::to_string(i), std::string(name));
    *uri = token;
    changed = true;
  }
  files.max_bytes = params.max_file_bytes;
  return changed;
}

// Refuses image buffer views outside their buffer (tinygltf hands those to the image callback
// unchecked).
void check_references(const nlohmann::json& doc, std::string_view name, SceneReadStats& stats) {
  const auto buffers = doc.value("buffers", nlohmann::json::array());
  const auto views = doc.value("bufferViews", nlohmann::json::array());
  const auto images = doc.value("images", nlohmann::json::array());
  stats.images_ignored = int64_t(images.size());
  for (size_t i = 0; i < images.size(); ++i) {
    if (!images[i].is_object() || !images[i].contains("bufferView")) continue;
    const uint64_t v = uint_member(images[i], "bufferView");
    const bool ok = v < views.size() && views[v].is_object() &&
                    uint_member(views[v], "buffer") < buffers.size() &&
                    uint_member(views[v], "byteOffset") <=
                        uint_member(buffers[uint_member(views[v], "buffer")], "byteLength");
    if (!ok) fail(name, "image " + std::to_string(i) + " has a buffer view outside its buffer");
  }
}

// tinygltf (built without its own Draco support) refuses an indices accessor without a buffer
// view, which is what a KHR_draco_mesh_compression primitive has: such a primitive's `indices`
// moves into its extension object, where expand_draco_primitives() takes it from. Returns whether
// anything moved.
bool move_draco_indices(nlohmann::json& doc) {
  bool moved = false;
  auto meshes = doc.find("meshes");
  if (meshes == doc.end() || !meshes->is_array()) return false;
  for (auto& mesh : *meshes) {
    if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array())
      continue;
    for (auto& p : mesh["primitives"]) {
      if (!p.is_object() || !p.contains("indices") || !p.contains("extensions")) continue;
      auto& ext = p["extensions"];
      if (!ext.is_object() || !ext.contains(kDracoExtension) || !ext[kDracoExtension].is_object())
        continue;
      ext[kDracoExtension]["indices"] = p["indices"];
      p.erase("indices");
      moved = true;
    }
  }
  return moved;
}

// The GLB of `json` and the BIN chunk of `chunks` (a copy of the file with a new JSON chunk).
std::vector<uint8_t> rebuild_glb(std::string json, std::span<const uint8_t> bytes,
                                 const GlbChunks& chunks) {
  while (json.size() % 4 != 0) json += ' ';
  std::vector<uint8_t> out;
  auto u32 = [&out](uint64_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
  };
  const uint64_t bin_at = 20 + chunks.json.size();
  const uint64_t rest = bytes.size() - bin_at;  // the BIN chunk with its header, if any
  u32(kGlbMagic);
  u32(2);
  u32(12 + 8 + json.size() + rest);
  u32(json.size());
  u32(kChunkJson);
  out.insert(out.end(), json.begin(), json.end());
  out.insert(out.end(), bytes.begin() + long(bin_at), bytes.end());
  return out;
}

// File system callbacks that open only the buffer files resolve_buffer_files() allowed (external
// images are not read by tinygltf at all: TINYGLTF_NO_EXTERNAL_IMAGE).
bool allowed_file_exists(const std::string& path, void* files) {
  return static_cast<const BufferFiles*>(files)->paths.count(path) > 0;
}
std::string same_path(const std::string& path, void*) { return path; }
bool read_allowed(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                  void* files) {
  const BufferFiles& f = *static_cast<const BufferFiles*>(files);
  const auto it = f.paths.find(path);
  std::error_code ec;
  const uint64_t size = it == f.paths.end() ? 0 : std::filesystem::file_size(it->second, ec);
  if (it == f.paths.end() || ec || size > f.max_bytes) {
    if (err) *err = ec ? ec.message() : "not readable here, or over the file size limit";
    return false;
  }
  std::ifstream in(it->second, std::ios::binary);
  out->resize(size);
  if (!in.read(reinterpret_cast<char*>(out->data()), std::streamsize(size))) {
    if (err) *err = "cannot be read";
    return false;
  }
  return true;
}
bool no_write(std::string*, const std::string&, const std::vector<unsigned char>&, void*) {
  return false;
}
// Images are decoded later, only those a base colour uses (gltf_colour.cpp). The bytes of a
// data: URI exist only here, so they are kept as is; a buffer view's bytes are left where they are
// (tinygltf passes them unchecked against their buffer) and read later with checks.
bool keep_image(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                const unsigned char* bytes, int size, void* read_colour) {
  if (*static_cast<const bool*>(read_colour) && image->bufferView < 0 && bytes && size > 0) {
    image->image.assign(bytes, bytes + size);
    image->as_is = true;
  }
  return true;
}

std::string first_line(const std::string& s) { return printable(s.substr(0, s.find('\n'))); }

}  // namespace

tinygltf::Model load_model(std::span<const uint8_t> bytes, std::string_view name,
                           const GltfReadParams& params, SceneReadStats& stats) {
  if (bytes.size() > std::numeric_limits<uint32_t>::max())
    fail(name, "larger than the 4 GiB a glTF can address");
  const bool binary = bytes.size() >= 4 && read_u32(bytes.data()) == kGlbMagic;
  GlbChunks chunks;
  if (binary)
    chunks = split_glb(bytes, name);
  else
    chunks.json = {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
  if (chunks.json.size() > params.max_json_bytes)
    fail(name, "JSON of " + std::to_string(chunks.json.size()) + " bytes exceeds the limit of " +
                   std::to_string(params.max_json_bytes));
  check_depth(chunks.json, params.max_json_depth, name);
  nlohmann::json doc = nlohmann::json::parse(chunks.json, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || !doc.is_object()) fail(name, "not a glTF JSON object");
  check_references(doc, name, stats);
  BufferFiles files;
  const bool renamed = resolve_buffer_files(doc, name, params, files);
  std::string moved_json;  // the JSON tinygltf parses when Draco indices moved or URIs changed
  std::vector<uint8_t> moved_glb;
  if (move_draco_indices(doc) || renamed) {
    moved_json = doc.dump();
    if (binary) {
      moved_glb = rebuild_glb(std::move(moved_json), bytes, chunks);
      bytes = moved_glb;
    } else {
      chunks.json = moved_json;
    }
  }
  doc = nlohmann::json();  // tinygltf parses its own copy; free ours first

  tinygltf::TinyGLTF loader;
  loader.SetFsCallbacks({&allowed_file_exists, &same_path, &read_allowed, &no_write, &files});
  loader.SetImageLoader(&keep_image, const_cast<bool*>(&params.read_colour));
  tinygltf::Model model;
  std::string err, warn;
  const bool ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(),
                                                       unsigned(bytes.size()), "")
                         : loader.LoadASCIIFromString(&model, &err, &warn, chunks.json.data(),
                                                      unsigned(chunks.json.size()), "");
  if (!ok) fail(name, "invalid glTF: " + first_line(err.empty() ? warn : err));
  return model;
}

}  // namespace stipple::gltf_detail
