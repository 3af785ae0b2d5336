// Checked reading of glTF accessors: index, component type, element type, offset, stride and count
// are checked against the accessor's buffer view and buffer before a byte is read, in 64-bit
// arithmetic that cannot overflow for any 32-bit count.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "scene/gltf_internal.h"

namespace stipple::gltf_detail {
namespace {

int component_size(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
  }
}

int type_components(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;  // MAT2 / MAT3 are never used here (and need column padding)
  }
}

const char* component_name(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
    case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT";
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT";
    default: return "an unknown component type";
  }
}

// A checked view of an accessor's bytes: element i starts at data + i * stride.
struct View {
  const uint8_t* data = nullptr;
  size_t count = 0;
  size_t stride = 0;
  int component_type = 0;
  int components = 0;
  bool normalized = false;
};

View checked_view(const tinygltf::Model& model, int index, const AccessorUse& use,
                  std::string_view name) {
  const std::string what = std::string(use.what) + " accessor " + std::to_string(index);
  if (index < 0 || size_t(index) >= model.accessors.size()) fail(name, what + " does not exist");
  const tinygltf::Accessor& a = model.accessors[size_t(index)];
  if (a.sparse.isSparse) throw Unsupported(std::string(name) + ": " + what + " is sparse");
  View v;
  v.component_type = a.componentType;
  v.components = type_components(a.type);
  v.normalized = a.normalized;
  v.count = a.count;
  if (std::find(use.component_types.begin(), use.component_types.end(), a.componentType) ==
      use.component_types.end())
    fail(name, what + " has the wrong component type " + component_name(a.componentType));
  if (v.components != use.components)
    fail(name, what + " has " + std::to_string(v.components) + " components, expected " +
                   std::to_string(use.components));
  if (v.count == 0) fail(name, what + " is empty");
  const uint64_t element = uint64_t(component_size(a.componentType)) * uint64_t(v.components);
  // Without a buffer view an accessor is all zeros (meant for sparse accessors): its count would
  // be the only bound on what we allocate, so it is refused.
  if (a.bufferView < 0) fail(name, what + " has no buffer view");
  if (size_t(a.bufferView) >= model.bufferViews.size())
    fail(name, what + " names buffer view " + std::to_string(a.bufferView) + ", which does not exist");
  const tinygltf::BufferView& bv = model.bufferViews[size_t(a.bufferView)];
  if (bv.buffer < 0 || size_t(bv.buffer) >= model.buffers.size())
    fail(name, what + ": its buffer view names a buffer that does not exist");
  const uint64_t buffer_size = model.buffers[size_t(bv.buffer)].data.size();
  if (bv.byteOffset > buffer_size || bv.byteLength > buffer_size - bv.byteOffset)
    fail(name, what + ": its buffer view lies beyond its buffer");
  v.stride = bv.byteStride != 0 ? bv.byteStride : size_t(element);
  if (v.stride < element || v.stride > 252)
    fail(name, what + " has a byte stride " + std::to_string(v.stride) + " that does not fit it");
  if (a.byteOffset % size_t(component_size(a.componentType)) != 0)
    fail(name, what + " is not aligned to its component size");
  // count <= 2^32 and stride <= 252: the product fits in 64 bits.
  if (v.count > (uint64_t(1) << 32) || a.byteOffset > bv.byteLength ||
      uint64_t(v.count - 1) * v.stride + element > bv.byteLength - a.byteOffset)
    fail(name, what + " (offset " + std::to_string(a.byteOffset) + ", count " +
                   std::to_string(v.count) + ") lies beyond its buffer view of " +
                   std::to_string(bv.byteLength) + " bytes");
  v.data = model.buffers[size_t(bv.buffer)].data.data() + bv.byteOffset + a.byteOffset;
  return v;
}

template <typename T>
T load(const uint8_t* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  return value;
}

// One component as a float; normalized integers map to [0, 1] or [-1, 1] as glTF specifies.
float component_value(const uint8_t* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return load<float>(p);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? *p / 255.0f : float(*p);
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const float c = float(int8_t(*p));
      return normalized ? std::max(c / 127.0f, -1.0f) : c;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      const float c = float(load<uint16_t>(p));
      return normalized ? c / 65535.0f : c;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      const float c = float(load<int16_t>(p));
      return normalized ? std::max(c / 32767.0f, -1.0f) : c;
    }
    default: return float(load<uint32_t>(p));
  }
}

uint32_t component_uint(const uint8_t* p, int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return *p;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return load<uint16_t>(p);
    default: return load<uint32_t>(p);
  }
}

// Every component of a checked accessor through `convert(bytes, component type, normalized)`.
template <typename T, typename Convert>
std::vector<T> read_components(const tinygltf::Model& model, int index, const AccessorUse& use,
                               std::string_view name, Convert convert) {
  const View v = checked_view(model, index, use, name);
  std::vector<T> out(v.count * size_t(v.components));
  const size_t csize = size_t(component_size(v.component_type));
  for (size_t i = 0; i < v.count; ++i) {
    const uint8_t* e = v.data + i * v.stride;
    for (int c = 0; c < v.components; ++c)
      out[i * size_t(v.components) + size_t(c)] =
          convert(e + size_t(c) * csize, v.component_type, v.normalized);
  }
  return out;
}

}  // namespace

size_t accessor_count(const tinygltf::Model& model, int index, const char* what,
                      std::string_view name) {
  if (index < 0 || size_t(index) >= model.accessors.size())
    fail(name, std::string(what) + " accessor " + std::to_string(index) + " does not exist");
  return model.accessors[size_t(index)].count;
}

std::vector<float> read_floats(const tinygltf::Model& model, int index, const AccessorUse& use,
                               std::string_view name) {
  std::vector<float> out = read_components<float>(model, index, use, name, component_value);
  for (float f : out)
    if (!std::isfinite(f)) fail(name, std::string(use.what) + " accessor " +
                                          std::to_string(index) + " holds a non-finite value");
  return out;
}

std::vector<uint32_t> read_uints(const tinygltf::Model& model, int index, const AccessorUse& use,
                                 std::string_view name) {
  return read_components<uint32_t>(model, index, use, name,
                                   [](const uint8_t* p, int type, bool) { return component_uint(p, type); });
}

}  // namespace stipple::gltf_detail
