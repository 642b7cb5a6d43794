// libextern_draco.so: the small C decoding interface that Blender's glTF
// importer loads with ctypes (io_scene_gltf2/blender/imp/
// gltf2_io_draco_compression_extension.py) to read KHR_draco_mesh_compression.
// Debian's Blender ships without it; this one is built on Debian's libdraco.
// Point BLENDER_EXTERN_DRACO_LIBRARY_PATH at the file (not its folder).
//
// The importer's sequence: decoderCreate, decoderDecode(buffer), then for the
// indices decoderGetIndexCount / decoderReadIndices(componentType) /
// decoderGetIndicesByteLength / decoderCopyIndices, and for each attribute
// (by its Draco unique id) decoderGetVertexCount / decoderReadAttribute(
// componentType, accessorType) / decoderGetAttributeByteLength /
// decoderCopyAttribute, and decoderRelease. Every function tolerates a null
// or undecoded decoder and reports failure instead of crashing, because a
// crash here takes Blender down with it.

#include <draco/compression/decode.h>
#include <draco/mesh/mesh.h>

#include <cstdint>
#include <algorithm>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace {

struct DracoDecoder {
  std::unique_ptr<draco::Mesh> mesh;
  std::vector<uint8_t> indices;
  std::map<uint32_t, std::vector<uint8_t>> attributes;  // by unique id
};

// glTF component types (accessor.componentType).
constexpr uint32_t kByte = 5120, kUnsignedByte = 5121, kShort = 5122, kUnsignedShort = 5123,
                   kUnsignedInt = 5125, kFloat = 5126;

int components_of(const char* type) {
  if (type == nullptr) return 0;
  static const std::pair<const char*, int> table[] = {
      {"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4}, {"MAT2", 4}, {"MAT3", 9}, {"MAT4", 16}};
  for (const auto& [name, n] : table)
    if (std::strcmp(type, name) == 0) return n;
  return 0;
}

template <typename T>
bool convert_attribute(const draco::Mesh& mesh, const draco::PointAttribute& att, int components,
                       std::vector<uint8_t>& out) {
  const size_t points = mesh.num_points();
  out.assign(points * size_t(components) * sizeof(T), 0);
  T* dst = reinterpret_cast<T*>(out.data());
  std::vector<T> value(size_t(std::max<int>(components, att.num_components())));
  for (draco::PointIndex p(0); p < mesh.num_points(); ++p) {
    std::fill(value.begin(), value.end(), T(0));
    if (!att.ConvertValue<T>(att.mapped_index(p), int8_t(components), value.data())) return false;
    std::memcpy(dst + size_t(p.value()) * size_t(components), value.data(), sizeof(T) * size_t(components));
  }
  return true;
}

template <typename T>
bool convert_indices(const draco::Mesh& mesh, std::vector<uint8_t>& out) {
  const size_t faces = mesh.num_faces();
  out.assign(faces * 3 * sizeof(T), 0);
  T* dst = reinterpret_cast<T*>(out.data());
  for (draco::FaceIndex f(0); f < mesh.num_faces(); ++f) {
    const draco::Mesh::Face& face = mesh.face(f);
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = face[k].value();
      if (uint64_t(v) > uint64_t(std::numeric_limits<T>::max())) return false;
      dst[size_t(f.value()) * 3 + size_t(k)] = T(v);
    }
  }
  return true;
}

DracoDecoder* as_decoder(void* p) { return static_cast<DracoDecoder*>(p); }

}  // namespace

extern "C" {

__attribute__((visibility("default"))) void* decoderCreate() { return new DracoDecoder(); }

__attribute__((visibility("default"))) void decoderRelease(void* decoder) { delete as_decoder(decoder); }

__attribute__((visibility("default"))) bool decoderDecode(void* decoder, const void* data, size_t byte_length) {
  DracoDecoder* d = as_decoder(decoder);
  if (d == nullptr || data == nullptr) return false;
  d->mesh.reset();
  d->indices.clear();
  d->attributes.clear();
  draco::DecoderBuffer buffer;
  buffer.Init(static_cast<const char*>(data), byte_length);
  draco::Decoder dec;
  auto result = dec.DecodeMeshFromBuffer(&buffer);
  if (!result.ok() || result.value() == nullptr) return false;
  d->mesh = std::move(result).value();
  return true;
}

__attribute__((visibility("default"))) uint32_t decoderGetVertexCount(void* decoder) {
  DracoDecoder* d = as_decoder(decoder);
  return d != nullptr && d->mesh ? d->mesh->num_points() : 0;
}

__attribute__((visibility("default"))) uint32_t decoderGetIndexCount(void* decoder) {
  DracoDecoder* d = as_decoder(decoder);
  return d != nullptr && d->mesh ? d->mesh->num_faces() * 3 : 0;
}

__attribute__((visibility("default"))) bool decoderAttributeIsNormalized(void* decoder, uint32_t id) {
  DracoDecoder* d = as_decoder(decoder);
  if (d == nullptr || !d->mesh) return false;
  const draco::PointAttribute* att = d->mesh->GetAttributeByUniqueId(id);
  return att != nullptr && att->normalized();
}

__attribute__((visibility("default"))) bool decoderReadAttribute(void* decoder, uint32_t id,
                                                                  size_t component_type,
                                                                  const char* data_type) {
  DracoDecoder* d = as_decoder(decoder);
  if (d == nullptr || !d->mesh) return false;
  const draco::PointAttribute* att = d->mesh->GetAttributeByUniqueId(id);
  const int components = components_of(data_type);
  if (att == nullptr || components == 0) return false;
  std::vector<uint8_t> out;
  bool ok = false;
  switch (component_type) {
    case kByte: ok = convert_attribute<int8_t>(*d->mesh, *att, components, out); break;
    case kUnsignedByte: ok = convert_attribute<uint8_t>(*d->mesh, *att, components, out); break;
    case kShort: ok = convert_attribute<int16_t>(*d->mesh, *att, components, out); break;
    case kUnsignedShort: ok = convert_attribute<uint16_t>(*d->mesh, *att, components, out); break;
    case kUnsignedInt: ok = convert_attribute<uint32_t>(*d->mesh, *att, components, out); break;
    case kFloat: ok = convert_attribute<float>(*d->mesh, *att, components, out); break;
    default: return false;
  }
  if (!ok) return false;
  d->attributes[id] = std::move(out);
  return true;
}

__attribute__((visibility("default"))) size_t decoderGetAttributeByteLength(void* decoder, uint32_t id) {
  DracoDecoder* d = as_decoder(decoder);
  if (d == nullptr) return 0;
  auto it = d->attributes.find(id);
  return it == d->attributes.end() ? 0 : it->second.size();
}

__attribute__((visibility("default"))) void decoderCopyAttribute(void* decoder, uint32_t id, void* out) {
  DracoDecoder* d = as_decoder(decoder);
  if (d == nullptr || out == nullptr) return;
  auto it = d->attributes.find(id);
  if (it != d->attributes.end() && !it->second.empty())
    std::memcpy(out, it->second.data(), it->second.size());
}

__attribute__((visibility("default"))) bool decoderReadIndices(void* decoder, size_t component_type) {
  DracoDecoder* d = as_decoder(decoder);
  if (d == nullptr || !d->mesh) return false;
  switch (component_type) {
    case kUnsignedByte: return convert_indices<uint8_t>(*d->mesh, d->indices);
    case kUnsignedShort: return convert_indices<uint16_t>(*d->mesh, d->indices);
    case kUnsignedInt: return convert_indices<uint32_t>(*d->mesh, d->indices);
    default: return false;
  }
}

__attribute__((visibility("default"))) size_t decoderGetIndicesByteLength(void* decoder) {
  DracoDecoder* d = as_decoder(decoder);
  return d == nullptr ? 0 : d->indices.size();
}

__attribute__((visibility("default"))) void decoderCopyIndices(void* decoder, void* out) {
  DracoDecoder* d = as_decoder(decoder);
  if (d == nullptr || out == nullptr || d->indices.empty()) return;
  std::memcpy(out, d->indices.data(), d->indices.size());
}

}  // extern "C"
