#pragma once
// Draco-compressed twins of the test scenes (KHR_draco_mesh_compression), made with the project's
// encoder (scene/gltf_draco.h): what most exporters for the web write.
#include "gltf_writer.h"

namespace stipple::test {

struct DracoDocParams {
  // false: edgebreaker, which reorders vertices and triangles (as glTF exporters usually write);
  // primitives with morph targets are then left uncompressed (their deltas would no longer line
  // up). true: sequential, order kept, morph-target primitives compressed too.
  bool sequential = false;
  int position_bits = 14;  // Draco's and glTF-Transform's default
};

// `doc` with every indexed TRIANGLES primitive's POSITION, indices and (when present) JOINTS_0 /
// WEIGHTS_0 Draco-compressed: one payload buffer view per primitive, accessors without buffer
// views whose counts, types and POSITION bounds describe the decoded data, the extension in
// extensionsUsed and extensionsRequired. The uncompressed accessors stay in the file, unused.
GltfDoc draco_compressed(const GltfDoc& doc, const DracoDocParams& params = {});

}  // namespace stipple::test
