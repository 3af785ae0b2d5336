#pragma once
// Cheap checks of an upload before it is queued. The server never parses a mesh: it decides the
// format from the request and looks at the first bytes; the worker's loader does the rest.
#include <cstdint>
#include <string>
#include <string_view>

namespace stipple::server {

// The format named by ?format=, else by the Content-Type, else by the extension of the client's
// file name (used for nothing else). Returns "obj", "ply", "stl", "off", "gltf" or "glb"
// (model/gltf+json, model/gltf-binary).
// Throws Unsupported for an unknown format name or type, or when nothing names a format.
std::string detect_format(std::string_view query_format, std::string_view content_type,
                          std::string_view filename);

// Checks size and magic: empty, no "ply" header, no "OFF" header, binary STL whose size does not
// match its triangle count, binary bytes in an OBJ, a GLB header that is not glTF 2 or whose
// length is not the upload's, a .gltf that is not JSON text opening an object. `head` is the first
// bytes of the upload (at least 4 KiB when the upload is that large). Throws InvalidInput with a
// one-line reason.
void check_mesh_magic(std::string_view format, std::string_view head, uint64_t size);

}  // namespace stipple::server
