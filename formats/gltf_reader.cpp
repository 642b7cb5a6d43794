#include "formats/gltf_reader.h"

#include "formats/tinygltf.h"

#include <draco/compression/decode.h>
#include <draco/mesh/mesh.h>

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

#include <nlohmann/json.hpp>
#include <map>
#include <set>
#include <tbb/parallel_for.h>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "exporter/density.h"
#include "formats/gltf_prescan.h"
#include "formats/image_io.h"
#include "formats/uri.h"

namespace lumitex {

namespace {

// KHR_materials_specular with a zero specularFactor or a black
// specularColorFactor switches the specular lobe off (Blender writes the
// latter for Specular 0): that material is diffuse.
bool has_specular_extension(const tinygltf::Material& g) {
  auto it = g.extensions.find("KHR_materials_specular");
  if (it == g.extensions.end()) return false;
  const tinygltf::Value& v = it->second;
  if (v.Has("specularFactor") && v.Get("specularFactor").IsNumber() && v.Get("specularFactor").GetNumberAsDouble() == 0.0)
    return false;
  if (v.Has("specularColorFactor") && v.Get("specularColorFactor").IsArray()) {
    const tinygltf::Value& c = v.Get("specularColorFactor");
    bool black = c.ArrayLen() == 3;
    for (size_t i = 0; i < c.ArrayLen(); ++i)
      black = black && c.Get(int(i)).IsNumber() && c.Get(int(i)).GetNumberAsDouble() == 0.0;
    if (black) return false;
  }
  return true;
}

// The file a buffer's or image's uri names in the input's folder `dir`; empty
// for a data URI or none.
std::string external_file(const std::string& dir, const std::string& uri) {
  if (uri.empty() || uri.rfind("data:", 0) == 0) return std::string();
  return dir + "/" + uri_decode(uri);
}

// The whole of a regular, non-empty file, in one read; false for anything
// else (missing, empty, a folder, a pipe).
bool read_file(const std::string& file, std::vector<uint8_t>* out) {
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (f == nullptr) return false;
  struct stat st {};
  bool ok = ::fstat(fileno(f), &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0;
  if (ok) {
    out->resize(size_t(st.st_size));
    ok = std::fread(out->data(), 1, out->size(), f) == out->size();
  }
  std::fclose(f);
  return ok;
}

// tinygltf hands every embedded image's bytes here (external files it leaves
// unread, formats/tinygltf.h); decoding happens later (decode_textures).
bool keep_image_bytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                      const unsigned char* bytes, int size, void*) {
  image->image.assign(bytes, bytes + size);
  image->width = image->height = -1;  // still encoded
  return true;
}

struct Reader {
  std::string path;
  std::string dir;  // the folder relative URIs start from
  tinygltf::Model model;
  Scene scene;
  std::map<std::pair<int, bool>, int> texture_cache;  // (glTF texture, sRGB) -> Scene texture
  struct PendingTexture {
    int image;  // into model.images
    bool srgb;
    std::string file;  // an external image's path, read when decoded; empty: the bytes are in model.images
  };
  std::vector<PendingTexture> pending;  // per Scene texture, decoded by decode_textures()
  uint64_t max_memory = uint64_t(8) << 30;
  ReadOptions opt;

  std::string prim_where(int mesh, int prim) const {
    std::ostringstream o;
    o << path << ": mesh '" << model.meshes[mesh].name << "' (" << mesh << ") primitive " << prim;
    return o.str();
  }

  // The bytes [offset, offset + length) of buffer view `view`, checked against
  // its buffer and the view rules of glTF 2.0 (3.6.2: byteStride 4..252, a
  // multiple of 4; byteLength at least 1).
  Status view_bytes(int view, const std::string& what, const unsigned char** data, size_t* length, size_t* stride) {
    if (view < 0 || view >= int(model.bufferViews.size()))
      return Status::error(what + " names buffer view " + std::to_string(view) + ", which does not exist");
    const tinygltf::BufferView& bv = model.bufferViews[view];
    std::string vw = what + "'s buffer view " + std::to_string(view);
    if (bv.buffer < 0 || bv.buffer >= int(model.buffers.size())) return Status::error(vw + " names no buffer");
    const std::vector<unsigned char>& buf = model.buffers[bv.buffer].data;
    if (bv.byteLength < 1) return Status::error(vw + " has byteLength 0 (glTF requires at least 1)");
    if (bv.byteOffset > buf.size() || bv.byteLength > buf.size() - bv.byteOffset)
      return Status::error(vw + " reaches past the end of its buffer");
    if (bv.byteStride != 0 && (bv.byteStride < 4 || bv.byteStride > 252 || bv.byteStride % 4 != 0))
      return Status::error(vw + " has byteStride " + std::to_string(bv.byteStride) +
                           " (glTF allows 4 to 252, a multiple of 4)");
    *data = buf.data() + bv.byteOffset;
    *length = bv.byteLength;
    if (stride) *stride = bv.byteStride;
    return Status();
  }

  static bool valid_component_type(int ct) {
    return ct == TINYGLTF_COMPONENT_TYPE_BYTE || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
           ct == TINYGLTF_COMPONENT_TYPE_SHORT || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
           ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT || ct == TINYGLTF_COMPONENT_TYPE_FLOAT;
  }

  static double component(const unsigned char* p, int type, bool normalized) {
    switch (type) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: { float f; std::memcpy(&f, p, 4); return f; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? *p / 255.0 : *p;
      case TINYGLTF_COMPONENT_TYPE_BYTE: { int8_t b; std::memcpy(&b, p, 1); return normalized ? std::max(b / 127.0, -1.0) : b; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t v; std::memcpy(&v, p, 2); return normalized ? v / 65535.0 : v; }
      case TINYGLTF_COMPONENT_TYPE_SHORT: { int16_t v; std::memcpy(&v, p, 2); return normalized ? std::max(v / 32767.0, -1.0) : v; }
      default: { uint32_t v; std::memcpy(&v, p, 4); return v; }  // UNSIGNED_INT
    }
  }

  // Reads an accessor into doubles, `ncomp` per element, checking it against its
  // buffer and glTF 2.0's accessor rules (3.6.2): a component type glTF allows,
  // count at least 1, normalized only on 8- and 16-bit integers, offsets aligned
  // to the component size, elements no wider than the stride; sparse accessors
  // with strictly increasing indices inside the count.
  Status read_accessor(int index, const std::string& where, const std::string& what, int want_type,
                       std::vector<double>* out, bool* is_float = nullptr) {
    if (index < 0 || index >= int(model.accessors.size()))
      return Status::error(where + ": " + what + " names accessor " + std::to_string(index) + ", which does not exist");
    const tinygltf::Accessor& acc = model.accessors[index];
    const std::string aw = where + ": " + what + " (accessor " + std::to_string(index) + ")";
    int ncomp = tinygltf::GetNumComponentsInType(acc.type);
    if (want_type >= 0 && acc.type != want_type)
      return Status::error(where + ": " + what + " has accessor type with " + std::to_string(ncomp) +
                           " components, expected " + std::to_string(tinygltf::GetNumComponentsInType(want_type)));
    if (!valid_component_type(acc.componentType))
      return Status::error(aw + " has component type " + std::to_string(acc.componentType) +
                           ", which glTF 2.0 does not allow (5120-5123, 5125, 5126)");
    int csize = tinygltf::GetComponentSizeInBytes(acc.componentType);
    if (ncomp <= 0 || csize <= 0) return Status::error(where + ": " + what + " has an invalid component type");
    if (acc.normalized && (acc.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                           acc.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
      return Status::error(aw + " is normalized with a float or 32-bit component type; glTF allows that for 8- and 16-bit integers only");
    if (acc.count == 0) return Status::error(aw + " has count 0 (glTF requires at least 1)");
    if (is_float) *is_float = acc.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT;
    out->assign(acc.count * size_t(ncomp), 0.0);
    const size_t elem = size_t(ncomp) * csize;
    if (acc.bufferView >= 0) {
      const unsigned char* data;
      size_t length, stride;
      LUMITEX_RETURN_IF_ERROR(view_bytes(acc.bufferView, aw, &data, &length, &stride));
      const tinygltf::BufferView& bv = model.bufferViews[acc.bufferView];
      if (acc.byteOffset % csize != 0 || (bv.byteOffset + acc.byteOffset) % csize != 0)
        return Status::error(aw + " starts at byte " + std::to_string(bv.byteOffset + acc.byteOffset) +
                             ", not a multiple of its component size " + std::to_string(csize));
      if (stride != 0 && stride < elem)
        return Status::error(aw + "'s buffer view has byteStride " + std::to_string(stride) + ", less than an element's " +
                             std::to_string(elem) + " bytes");
      if (stride == 0) stride = elem;
      // Checked in this order so that absurd counts cannot overflow.
      if (acc.byteOffset > length || acc.count > (length - acc.byteOffset) / stride + 1 ||
          acc.byteOffset + stride * (acc.count - 1) + elem > length)
        return Status::error(where + ": " + what + " (accessor " + std::to_string(index) + ", " + std::to_string(acc.count) +
                             " elements) reaches past the end of its buffer");
      const unsigned char* base = data + acc.byteOffset;
      for (size_t i = 0; i < acc.count; ++i)
        for (int c = 0; c < ncomp; ++c)
          (*out)[i * ncomp + c] = component(base + i * stride + size_t(c) * csize, acc.componentType, acc.normalized);
    } else if (!acc.sparse.isSparse) {
      return Status::error(where + ": " + what + " has no buffer view");
    }
    if (acc.sparse.isSparse) {
      // glTF 3.6.2.3: `count` indices (unsigned, strictly increasing, below the
      // accessor's count) and as many values replace the base's elements.
      const auto& sp = acc.sparse;
      const std::string sw = aw + "'s sparse substitution";
      if (sp.count < 1 || size_t(sp.count) > acc.count)
        return Status::error(sw + " has count " + std::to_string(sp.count) + " (glTF allows 1 to the accessor's count " +
                             std::to_string(acc.count) + ")");
      const int ict = sp.indices.componentType;
      if (ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
          ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
        return Status::error(sw + "'s indices must be unsigned integers");
      const size_t isize = size_t(tinygltf::GetComponentSizeInBytes(ict));
      const unsigned char *idata, *vdata;
      size_t ilen, vlen, istride, vstride;
      LUMITEX_RETURN_IF_ERROR(view_bytes(sp.indices.bufferView, sw + "'s indices", &idata, &ilen, &istride));
      LUMITEX_RETURN_IF_ERROR(view_bytes(sp.values.bufferView, sw + "'s values", &vdata, &vlen, &vstride));
      if (istride != 0 || vstride != 0) return Status::error(sw + "'s buffer views must not have a byteStride");
      const size_t n = size_t(sp.count);
      if (size_t(sp.indices.byteOffset) % isize != 0 || size_t(sp.values.byteOffset) % size_t(csize) != 0)
        return Status::error(sw + " starts at an offset that is not a multiple of its component size");
      if (size_t(sp.indices.byteOffset) > ilen || n > (ilen - sp.indices.byteOffset) / isize ||
          size_t(sp.values.byteOffset) > vlen || n > (vlen - sp.values.byteOffset) / elem)
        return Status::error(sw + " (" + std::to_string(n) + " elements) reaches past the end of its buffer view");
      double previous = -1.0;
      for (size_t k = 0; k < n; ++k) {
        double at = component(idata + sp.indices.byteOffset + k * isize, ict, false);
        if (!(at > previous) || at >= double(acc.count))
          return Status::error(sw + ": index " + std::to_string(uint64_t(at)) + " at position " + std::to_string(k) +
                               (at >= double(acc.count) ? " is not below the accessor's count" : " does not increase"));
        previous = at;
        for (int c = 0; c < ncomp; ++c)
          (*out)[size_t(at) * ncomp + c] =
              component(vdata + sp.values.byteOffset + k * elem + size_t(c) * csize, acc.componentType, acc.normalized);
      }
    }
    return Status();
  }

  // A primitive's KHR_draco_mesh_compression data, decoded (by Draco itself, not
  // by tinygltf: see formats/tinygltf.h); `ids` maps attribute names to Draco's
  // unique ids.
  struct DracoData {
    std::unique_ptr<draco::Mesh> mesh;
    std::map<std::string, int> ids;
  };

  Status decode_draco(const tinygltf::Value& ext, const std::string& where, DracoData* d) {
    const std::string dw = where + ": KHR_draco_mesh_compression";
    if (!ext.IsObject() || !ext.Has("bufferView") || !ext.Get("bufferView").IsInt() || !ext.Has("attributes") ||
        !ext.Get("attributes").IsObject())
      return Status::error(dw + " needs a bufferView and an attributes object");
    const tinygltf::Value& attrs = ext.Get("attributes");
    for (const std::string& key : attrs.Keys()) {
      const tinygltf::Value& id = attrs.Get(key);
      if (!id.IsInt() || id.Get<int>() < 0) return Status::error(dw + " attribute " + key + " is not a Draco attribute id");
      d->ids[key] = id.Get<int>();
    }
    const unsigned char* data;
    size_t length;
    LUMITEX_RETURN_IF_ERROR(view_bytes(ext.Get("bufferView").Get<int>(), dw, &data, &length, nullptr));
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(data), length);
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok()) return Status::error(dw + " data does not decode: " + decoded.status().error_msg_string());
    d->mesh = std::move(decoded).value();
    if (!d->mesh || d->mesh->num_faces() == 0) return Status::error(dw + " data decodes to no triangles");
    return Status();
  }

  // An attribute from the decoded Draco mesh, in the shape its accessor declares
  // (which must agree with what was decoded).
  Status read_draco(const DracoData& d, int index, const std::string& where, const std::string& what, int want_type,
                    std::vector<double>* out, bool* is_float) {
    if (index < 0 || index >= int(model.accessors.size()))
      return Status::error(where + ": " + what + " names accessor " + std::to_string(index) + ", which does not exist");
    const tinygltf::Accessor& acc = model.accessors[index];
    const std::string dw = where + ": KHR_draco_mesh_compression " + what;
    const int ncomp = tinygltf::GetNumComponentsInType(acc.type);
    if (want_type >= 0 && acc.type != want_type)
      return Status::error(where + ": " + what + " has accessor type with " + std::to_string(ncomp) +
                           " components, expected " + std::to_string(tinygltf::GetNumComponentsInType(want_type)));
    if (acc.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
      return Status::error(dw + ": lumitex reads Draco-compressed attributes declared FLOAT only");
    const draco::PointAttribute* pa = d.mesh->GetAttributeByUniqueId(uint32_t(d.ids.at(what)));
    if (!pa) return Status::error(dw + " names Draco attribute id " + std::to_string(d.ids.at(what)) + ", which the data does not have");
    if (pa->num_components() != ncomp)
      return Status::error(dw + " decodes to " + std::to_string(int(pa->num_components())) + " components, its accessor declares " +
                           std::to_string(ncomp));
    const size_t n = d.mesh->num_points();
    if (acc.count != n)
      return Status::error(dw + "'s accessor declares " + std::to_string(acc.count) + " vertices, the data decodes to " +
                           std::to_string(n));
    // The raw floats, every index checked: Draco's ConvertValue() reads an
    // attribute's `normalized` flag, which a hostile stream can leave
    // uninitialised (fuzz_draco, UBSan: "load of value 150 ... type 'const bool'").
    if (pa->data_type() != draco::DT_FLOAT32 || pa->byte_stride() != int64_t(ncomp) * 4)
      return Status::error(dw + ": the Draco attribute is not " + std::to_string(ncomp) + " 32-bit floats a vertex");
    const draco::DataBuffer* buf = pa->buffer();
    if (!buf) return Status::error(dw + ": the Draco attribute has no data");
    if (!pa->is_mapping_identity() && pa->indices_map_size() < n)
      return Status::error(dw + ": the Draco attribute maps fewer vertices than the mesh has");
    if (is_float) *is_float = true;
    out->assign(n * size_t(ncomp), 0.0);
    const uint64_t size = buf->data_size(), stride = uint64_t(ncomp) * 4, offset = uint64_t(pa->byte_offset());
    for (size_t i = 0; i < n; ++i) {
      const uint64_t at = pa->mapped_index(draco::PointIndex(uint32_t(i))).value();
      if (offset > size || at >= (size - offset) / stride)
        return Status::error(dw + ": vertex " + std::to_string(i) + " lies past the Draco attribute's data");
      for (int c = 0; c < ncomp; ++c) {
        float f;
        std::memcpy(&f, buf->data() + offset + at * stride + 4 * uint64_t(c), 4);
        (*out)[i * ncomp + c] = f;
      }
    }
    return Status();
  }

  StatusOr<int> texture(int gltf_texture, bool srgb, const std::string& where) {
    auto key = std::make_pair(gltf_texture, srgb);
    auto it = texture_cache.find(key);
    if (it != texture_cache.end()) return it->second;
    if (gltf_texture < 0 || gltf_texture >= int(model.textures.size()))
      return Status::error(where + " names texture " + std::to_string(gltf_texture) + ", which does not exist");
    const tinygltf::Texture& t = model.textures[gltf_texture];
    int source = t.source;
    if (source < 0) {
      // KHR_texture_basisu / EXT_texture_webp may carry the source.
      for (const auto& ext : t.extensions)
        if (ext.second.Has("source")) source = ext.second.Get("source").GetNumberAsInt();
    }
    if (source < 0 || source >= int(model.images.size()))
      return Status::error(where + ": texture " + std::to_string(gltf_texture) + " has no image");
    const tinygltf::Image& img = model.images[source];
    std::string name = img.uri.empty() ? (img.name.empty() ? "image " + std::to_string(source) : img.name) : img.uri;
    // glTF 3.8.3: an image has a uri or a bufferView (with a mimeType), not both.
    const std::string iw = path + ": image '" + name + "' (" + std::to_string(source) + ")";
    if (img.bufferView >= 0 && !img.uri.empty()) return Status::error(iw + " has both a uri and a bufferView");
    if (img.bufferView >= 0 && img.mimeType.empty()) return Status::error(iw + " is in a bufferView without a mimeType");
    if (!img.mimeType.empty() && img.mimeType != "image/png" && img.mimeType != "image/jpeg" &&
        !(img.mimeType == "image/webp" && opt.shown_output))
      return Status::error(iw + " has mimeType '" + img.mimeType + "'; glTF 2.0 allows image/png and image/jpeg");
    if (t.sampler >= int(model.samplers.size()))
      return Status::error(where + ": texture " + std::to_string(gltf_texture) + " names sampler " + std::to_string(t.sampler) +
                           ", which does not exist");
    if (t.sampler >= 0) {
      const tinygltf::Sampler& sm = model.samplers[t.sampler];
      const std::string sw = path + ": sampler " + std::to_string(t.sampler);
      for (int w : {sm.wrapS, sm.wrapT})
        if (w != TINYGLTF_TEXTURE_WRAP_REPEAT && w != TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE && w != TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT)
          return Status::error(sw + " has wrap mode " + std::to_string(w) + " (glTF allows 33071, 33648, 10497)");
      if (sm.magFilter != -1 && sm.magFilter != TINYGLTF_TEXTURE_FILTER_NEAREST && sm.magFilter != TINYGLTF_TEXTURE_FILTER_LINEAR)
        return Status::error(sw + " has magFilter " + std::to_string(sm.magFilter) + " (glTF allows 9728, 9729)");
      if (sm.minFilter != -1 && (sm.minFilter < TINYGLTF_TEXTURE_FILTER_NEAREST ||
                                 (sm.minFilter > TINYGLTF_TEXTURE_FILTER_LINEAR && sm.minFilter < TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_NEAREST) ||
                                 sm.minFilter > TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR))
        return Status::error(sw + " has minFilter " + std::to_string(sm.minFilter) + " (glTF allows 9728, 9729, 9984-9987)");
    }
    // An external file (tinygltf left it unread, formats/tinygltf.h) is read
    // when decoded; here it must exist and hold something.
    std::string file;
    if (img.image.empty()) {
      file = external_file(dir, img.uri);
      struct stat st {};
      if (file.empty() || ::stat(file.c_str(), &st) != 0 || !S_ISREG(st.st_mode) || st.st_size == 0)
        return Status::error(path + ": image '" + name + "' is missing or empty");
    }
    Texture tex;
    tex.name = name;
    if (t.sampler >= 0) {
      auto wrap = [](int w) {
        return w == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE ? Wrap::ClampToEdge
             : w == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT ? Wrap::MirroredRepeat : Wrap::Repeat;
      };
      tex.wrap_s = wrap(model.samplers[t.sampler].wrapS);
      tex.wrap_t = wrap(model.samplers[t.sampler].wrapT);
    }
    int id = int(scene.textures.size());
    scene.textures.push_back(std::move(tex));
    pending.push_back({source, srgb, file});
    texture_cache[key] = id;
    return id;
  }

  // Decodes every texture the materials use, in parallel, once the geometry
  // says which of their levels a chart can reach: levels finer than that are
  // freed as soon as the chain is built, so memory follows what the export can
  // show, not the source images' size (docs/ENGINE.md, "Images"). An external
  // image file is read by the worker that decodes it and freed right after;
  // embedded images' bytes are freed once all are decoded.
  Status decode_textures() {
    const std::vector<double> uv = texture_uv_per_metre(scene, scene.textures.size());
    std::vector<Status> errors(pending.size());
    tbb::parallel_for(size_t(0), pending.size(), [&](size_t i) {
      Texture& tex = scene.textures[i];
      std::vector<uint8_t> file_bytes;
      if (!pending[i].file.empty() && !read_file(pending[i].file, &file_bytes)) {
        errors[i] = Status::error(path + ": image '" + tex.name + "' is missing or empty");
        return;
      }
      const std::vector<uint8_t>& bytes = pending[i].file.empty() ? model.images[pending[i].image].image : file_bytes;
      // Decoded at the first level the charts can reach where that needs no
      // full-size level: a JPEG down to 1/8 of its size by the decoder's own
      // scaling, a PNG as that mip level built from bands of rows.
      int w = 0, h = 0, reach = 0;
      if (opt.max_texels_per_metre > 0 && encoded_image_size(bytes, &w, &h))
        reach = first_reachable_level(w, h, uv[i], opt.max_texels_per_metre);
      StatusOr<TextureLevel> lv = decode_image(tex.name, bytes, pending[i].srgb, max_memory, reach);
      if (!lv.ok()) {
        errors[i] = Status::error(path + ": " + lv.status().message());
        return;
      }
      int reduced = 0;  // decode_image returns the image at w / 2^reduced
      while (reduced < reach && (w >> reduced) > lv.value().width) ++reduced;
      tex.levels.push_back(lv.take());
      build_mips(tex);
      if (reduced > 0) {  // levels[0] is the source's level `reduced`
        tex.first_level = reduced;
        tex.source_width = w;
        tex.source_height = h;
      }
      if (opt.max_texels_per_metre > 0)
        drop_finer_levels(tex, first_reachable_level(tex.width(), tex.height(), uv[i], opt.max_texels_per_metre));
    });
    for (const Status& e : errors) LUMITEX_RETURN_IF_ERROR(e);
    for (tinygltf::Image& im : model.images) std::vector<unsigned char>().swap(im.image);
    return Status();
  }

  Status texture_info(int index, int texcoord, bool srgb, const std::string& where, int* out) {
    if (index < 0) return Status();
    if (texcoord != 0)
      return Status::error(where + " uses TEXCOORD_" + std::to_string(texcoord) + "; lumitex reads material textures from TEXCOORD_0 only");
    StatusOr<int> t = texture(index, srgb, where);
    if (!t.ok()) return t.status();
    *out = t.value();
    return Status();
  }

  Status read_material(int index, Material* m) {
    const tinygltf::Material& g = model.materials[index];
    std::string where = path + ": material '" + g.name + "' (" + std::to_string(index) + ")";
    m->name = g.name.empty() ? "material " + std::to_string(index) : g.name;
    const auto& pbr = g.pbrMetallicRoughness;
    for (int c = 0; c < 3; ++c) m->color[c] = float(pbr.baseColorFactor[c]);
    LUMITEX_RETURN_IF_ERROR(texture_info(pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord, true,
                                         where + " baseColorTexture", &m->color_texture));
    bool specular = pbr.metallicFactor > 0.0 || pbr.metallicRoughnessTexture.index >= 0 ||
                    has_specular_extension(g) || g.extensions.count("KHR_materials_clearcoat");
    if (specular)
      scene.warnings.push_back(where + " is metallic or specular; lumitex models diffuse light only and treats it as diffuse");
    m->ktd = 0.0f;
    bool have_ktd = false;
    auto dt = g.extensions.find("KHR_materials_diffuse_transmission");
    if (dt != g.extensions.end()) {
      have_ktd = true;
      m->ktd = dt->second.Has("diffuseTransmissionFactor") ? float(dt->second.Get("diffuseTransmissionFactor").GetNumberAsDouble()) : 0.0f;
      if (dt->second.Has("diffuseTransmissionTexture")) {
        const tinygltf::Value& ti = dt->second.Get("diffuseTransmissionTexture");
        int tc = ti.Has("texCoord") ? ti.Get("texCoord").GetNumberAsInt() : 0;
        LUMITEX_RETURN_IF_ERROR(texture_info(ti.Get("index").GetNumberAsInt(), tc, false,
                                             where + " diffuseTransmissionTexture", &m->ktd_texture));
      }
    }
    const tinygltf::Value* lx = nullptr;
    if (g.extras.IsObject() && g.extras.Has("lumitex")) lx = &g.extras.Get("lumitex");
    if (!have_ktd && lx && lx->Has("ktd")) m->ktd = float(lx->Get("ktd").GetNumberAsDouble());
    if (lx && lx->Has("kd")) { m->kd = float(lx->Get("kd").GetNumberAsDouble()); m->kd_from_ktd = false; }
    else { m->kd = 1.0f - m->ktd; m->kd_from_ktd = true; }
    if (!(m->ktd >= 0.0f && m->ktd <= 1.0f) || !(m->kd >= 0.0f && m->kd <= 1.0f))
      return Status::error(where + ": kd and ktd must lie in [0, 1] (kd " + std::to_string(m->kd) + ", ktd " + std::to_string(m->ktd) + ")");
    double strength = 1.0;
    auto es = g.extensions.find("KHR_materials_emissive_strength");
    if (es != g.extensions.end() && es->second.Has("emissiveStrength"))
      strength = es->second.Get("emissiveStrength").GetNumberAsDouble();
    for (int c = 0; c < 3; ++c)
      if (!(pbr.baseColorFactor[c] >= 0.0 && pbr.baseColorFactor[c] <= 1.0) ||
          !(g.emissiveFactor[c] >= 0.0 && g.emissiveFactor[c] <= 1.0))
        return Status::error(where + ": baseColorFactor and emissiveFactor components must lie in [0, 1] (glTF 2.0; "
                             "brighter emission goes through KHR_materials_emissive_strength)");
    for (int c = 0; c < 3; ++c) m->self_lum_nits[c] = float(g.emissiveFactor[c] * strength);
    LUMITEX_RETURN_IF_ERROR(texture_info(g.emissiveTexture.index, g.emissiveTexture.texCoord, true,
                                         where + " emissiveTexture", &m->self_lum_texture));
    m->double_sided = g.doubleSided;
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(m->color[c]) || !std::isfinite(m->self_lum_nits[c]) || m->self_lum_nits[c] < 0)
        return Status::error(where + ": colour and emission must be finite and non-negative");
    return Status();
  }

  Status read_primitive(int mesh_index, int prim_index, int node, const glm::dmat4& world, bool mirrored,
                        Primitive* out, bool* skipped) {
    const tinygltf::Primitive& gp = model.meshes[mesh_index].primitives[prim_index];
    std::string where = prim_where(mesh_index, prim_index);
    *skipped = false;
    if (gp.mode == TINYGLTF_MODE_POINTS || gp.mode == TINYGLTF_MODE_LINE || gp.mode == TINYGLTF_MODE_LINE_LOOP ||
        gp.mode == TINYGLTF_MODE_LINE_STRIP) {
      scene.warnings.push_back(where + ": points or lines skipped (no surface to light)");
      *skipped = true;
      return Status();
    }
    if (gp.mode != TINYGLTF_MODE_TRIANGLES && gp.mode != TINYGLTF_MODE_TRIANGLE_STRIP && gp.mode != TINYGLTF_MODE_TRIANGLE_FAN && gp.mode != -1)
      return Status::error(where + ": unknown primitive mode " + std::to_string(gp.mode));
    auto attr = [&](const char* name) { auto it = gp.attributes.find(name); return it == gp.attributes.end() ? -1 : it->second; };
    int a_pos = attr("POSITION"), a_front = attr("_ILLUMINANCE_FRONT"), a_back = attr("_ILLUMINANCE_BACK");
    if (a_pos < 0) return Status::error(where + ": no POSITION attribute");
    if (a_front < 0 && !opt.shown_output)
      return Status::error(where + ": no _ILLUMINANCE_FRONT attribute (lux per vertex; see docs/USAGE.md)");
    DracoData draco;
    auto draco_ext = gp.extensions.find("KHR_draco_mesh_compression");
    if (draco_ext != gp.extensions.end()) {
      if (gp.mode != TINYGLTF_MODE_TRIANGLES && gp.mode != -1)
        return Status::error(where + ": KHR_draco_mesh_compression on a primitive that is not a triangle list");
      LUMITEX_RETURN_IF_ERROR(decode_draco(draco_ext->second, where, &draco));
      for (const auto& [name, id] : draco.ids)
        if (!gp.attributes.count(name))
          return Status::error(where + ": KHR_draco_mesh_compression names attribute " + name + ", which the primitive does not have");
    }
    // Every attribute through one door: Draco's data where the extension names
    // it, else the accessor's buffer view.
    auto read = [&](int index, const char* what, int want_type, std::vector<double>* out, bool* is_float_out) -> Status {
      if (draco.mesh && draco.ids.count(what)) return read_draco(draco, index, where, what, want_type, out, is_float_out);
      return read_accessor(index, where, what, want_type, out, is_float_out);
    };
    // glTF 3.7.2.1: POSITION is FLOAT (integer positions need KHR_mesh_quantization);
    // TEXCOORD_n and COLOR_0 are FLOAT or normalized unsigned 8/16-bit integers.
    auto float_or_normalized = [&](int index, const char* what) -> Status {
      if (index < 0 || index >= int(model.accessors.size())) return Status();
      const tinygltf::Accessor& a = model.accessors[index];
      if (a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) return Status();
      if (a.normalized && (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                           a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT))
        return Status();
      return Status::error(where + ": " + what + " must be FLOAT or normalized UNSIGNED_BYTE / UNSIGNED_SHORT (glTF 2.0)");
    };
    std::vector<double> pos, front, back, uv0, uv1, col0;
    bool is_float = false;
    LUMITEX_RETURN_IF_ERROR(read(a_pos, "POSITION", TINYGLTF_TYPE_VEC3, &pos, &is_float));
    if (!is_float)
      return Status::error(where + ": POSITION must be VEC3 FLOAT (integer positions need KHR_mesh_quantization, "
                           "which lumitex does not read)");
    size_t n = pos.size() / 3;
    if (a_front >= 0) {
      LUMITEX_RETURN_IF_ERROR(read(a_front, "_ILLUMINANCE_FRONT", TINYGLTF_TYPE_VEC3, &front, &is_float));
      if (!is_float) return Status::error(where + ": _ILLUMINANCE_FRONT must be VEC3 FLOAT");
    } else {
      front.assign(pos.size(), 0.0);
    }
    if (opt.shown_output && attr("COLOR_0") >= 0) {
      const int ac = attr("COLOR_0");
      const int type = model.accessors[ac].type;
      if (type != TINYGLTF_TYPE_VEC3 && type != TINYGLTF_TYPE_VEC4) return Status::error(where + ": COLOR_0 must be VEC3 or VEC4");
      LUMITEX_RETURN_IF_ERROR(float_or_normalized(ac, "COLOR_0"));
      LUMITEX_RETURN_IF_ERROR(read(ac, "COLOR_0", type, &col0, nullptr));
      const size_t nc = type == TINYGLTF_TYPE_VEC3 ? 3 : 4;
      if (col0.size() / nc != n) return Status::error(where + ": COLOR_0 and POSITION differ in count");
      std::vector<double> rgb;
      for (size_t i = 0; i < n; ++i)
        for (size_t c = 0; c < 3; ++c) rgb.push_back(col0[i * nc + c]);
      col0.swap(rgb);
    }
    if (front.size() != pos.size()) return Status::error(where + ": _ILLUMINANCE_FRONT has " + std::to_string(front.size() / 3) + " elements, POSITION " + std::to_string(n));
    if (a_back >= 0) {
      LUMITEX_RETURN_IF_ERROR(read(a_back, "_ILLUMINANCE_BACK", TINYGLTF_TYPE_VEC3, &back, &is_float));
      if (!is_float) return Status::error(where + ": _ILLUMINANCE_BACK must be VEC3 FLOAT");
      if (back.size() != pos.size()) return Status::error(where + ": _ILLUMINANCE_BACK has " + std::to_string(back.size() / 3) + " elements, POSITION " + std::to_string(n));
    }
    std::vector<double> sigma[2];
    for (int side = 0; side < 2 && !opt.shown_output; ++side) {
      const char* name = side ? "_ILLUMINANCE_BACK_SIGMA" : "_ILLUMINANCE_FRONT_SIGMA";
      if (attr(name) < 0) continue;
      LUMITEX_RETURN_IF_ERROR(read(attr(name), name, TINYGLTF_TYPE_VEC3, &sigma[side], &is_float));
      if (!is_float) return Status::error(where + ": " + name + " must be VEC3 FLOAT");
      if (sigma[side].size() != pos.size())
        return Status::error(where + ": " + name + " has " + std::to_string(sigma[side].size() / 3) + " elements, POSITION " + std::to_string(n));
    }
    if (attr("TEXCOORD_0") >= 0) {
      LUMITEX_RETURN_IF_ERROR(float_or_normalized(attr("TEXCOORD_0"), "TEXCOORD_0"));
      LUMITEX_RETURN_IF_ERROR(read(attr("TEXCOORD_0"), "TEXCOORD_0", TINYGLTF_TYPE_VEC2, &uv0, nullptr));
      if (uv0.size() / 2 != n) return Status::error(where + ": TEXCOORD_0 and POSITION differ in count");
    }
    if (attr("TEXCOORD_1") >= 0) {
      LUMITEX_RETURN_IF_ERROR(float_or_normalized(attr("TEXCOORD_1"), "TEXCOORD_1"));
      LUMITEX_RETURN_IF_ERROR(read(attr("TEXCOORD_1"), "TEXCOORD_1", TINYGLTF_TYPE_VEC2, &uv1, nullptr));
      if (uv1.size() / 2 != n) return Status::error(where + ": TEXCOORD_1 and POSITION differ in count");
    }
    std::vector<uint32_t> idx;
    if (draco.mesh) {
      // The triangles are Draco's; the indices accessor (if any; see
      // move_draco_indices) must agree.
      const size_t nf = draco.mesh->num_faces();
      const tinygltf::Value& ext = draco_ext->second;
      const int indices = ext.Has("lumitex_indices") && ext.Get("lumitex_indices").IsInt()
                              ? ext.Get("lumitex_indices").Get<int>() : gp.indices;
      if (indices >= 0) {
        if (indices >= int(model.accessors.size()))
          return Status::error(where + ": indices names accessor " + std::to_string(indices) + ", which does not exist");
        const tinygltf::Accessor& ia = model.accessors[indices];
        if (ia.count != 3 * nf)
          return Status::error(where + ": KHR_draco_mesh_compression indices accessor declares " + std::to_string(ia.count) +
                               " indices, the data decodes to " + std::to_string(3 * nf));
        const double most = ia.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ? 255.0
                          : ia.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 65535.0
                          : ia.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT ? 4294967295.0 : -1.0;
        if (most < 0) return Status::error(where + ": indices must be unsigned integers");
        if (double(n) > most)
          return Status::error(where + ": KHR_draco_mesh_compression: " + std::to_string(n) +
                               " vertices cannot be indexed by the indices accessor's component type");
      }
      idx.reserve(3 * nf);
      for (draco::FaceIndex f(0); f < uint32_t(nf); ++f)
        for (int k = 0; k < 3; ++k) {
          const uint32_t v = draco.mesh->face(f)[k].value();
          if (v >= n) return Status::error(where + ": KHR_draco_mesh_compression data has a vertex index out of range");
          idx.push_back(v);
        }
    } else if (gp.indices >= 0) {
      std::vector<double> raw;
      LUMITEX_RETURN_IF_ERROR(read_accessor(gp.indices, where, "indices", TINYGLTF_TYPE_SCALAR, &raw));
      const tinygltf::Accessor& ia = model.accessors[gp.indices];
      int ct = ia.componentType;
      if (ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT && ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
        return Status::error(where + ": indices must be unsigned integers");
      if (ia.normalized) return Status::error(where + ": indices must not be normalized");
      if (ia.bufferView >= 0 && model.bufferViews[ia.bufferView].byteStride != 0)
        return Status::error(where + ": the indices' buffer view has a byteStride, which glTF forbids for indices");
      // glTF 3.7.2.1: the largest value of the type (primitive restart) must not be an index.
      const double restart = ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ? 255.0
                           : ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 65535.0 : 4294967295.0;
      idx.reserve(raw.size());
      for (size_t i = 0; i < raw.size(); ++i) {
        if (raw[i] == restart) {
          std::ostringstream o;
          o << where << ": index " << uint64_t(raw[i]) << " at position " << i
            << " is the primitive-restart value of its type, which glTF forbids";
          return Status::error(o.str());
        }
        if (raw[i] >= double(n)) {
          std::ostringstream o;
          o << where << ": index " << uint64_t(raw[i]) << " at position " << i << " is out of range (" << n << " vertices)";
          return Status::error(o.str());
        }
        idx.push_back(uint32_t(raw[i]));
      }
    } else {
      for (size_t i = 0; i < n; ++i) idx.push_back(uint32_t(i));
    }
    // Strips and fans become lists, keeping every triangle counter-clockwise.
    std::vector<uint32_t> tris;
    if (gp.mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
      for (size_t i = 2; i < idx.size(); ++i) {
        if (i % 2 == 0) tris.insert(tris.end(), {idx[i - 2], idx[i - 1], idx[i]});
        else tris.insert(tris.end(), {idx[i - 1], idx[i - 2], idx[i]});
      }
    } else if (gp.mode == TINYGLTF_MODE_TRIANGLE_FAN) {
      for (size_t i = 2; i < idx.size(); ++i) tris.insert(tris.end(), {idx[0], idx[i - 1], idx[i]});
    } else {
      if (idx.size() % 3) return Status::error(where + ": " + std::to_string(idx.size()) + " indices is not a whole number of triangles");
      tris = std::move(idx);
    }
    if (mirrored)  // a mirroring transform turns counter-clockwise into clockwise
      for (size_t t = 0; t + 2 < tris.size(); t += 3) std::swap(tris[t + 1], tris[t + 2]);

    out->mesh_name = model.meshes[mesh_index].name;
    out->mesh = mesh_index;
    out->primitive = prim_index;
    out->node = node;
    out->indices = std::move(tris);
    out->positions_m.resize(n);
    out->illuminance_front_lux.resize(n);
    out->illuminance_back_lux.assign(n, glm::vec3(0.0f));
    for (size_t v = 0; v < n; ++v) {
      out->positions_m[v] = glm::dvec3(world * glm::dvec4(pos[3 * v], pos[3 * v + 1], pos[3 * v + 2], 1.0));
      out->illuminance_front_lux[v] = glm::vec3(front[3 * v], front[3 * v + 1], front[3 * v + 2]);
      if (!back.empty()) out->illuminance_back_lux[v] = glm::vec3(back[3 * v], back[3 * v + 1], back[3 * v + 2]);
    }
    for (int side = 0; side < 2; ++side) {
      if (sigma[side].empty()) continue;
      std::vector<glm::vec3>& dst = side ? out->illuminance_back_sigma_lux : out->illuminance_front_sigma_lux;
      dst.resize(n);
      for (size_t v = 0; v < n; ++v) dst[v] = glm::vec3(sigma[side][3 * v], sigma[side][3 * v + 1], sigma[side][3 * v + 2]);
    }
    if (!uv0.empty()) {
      out->uv0.resize(n);
      for (size_t v = 0; v < n; ++v) out->uv0[v] = glm::vec2(uv0[2 * v], uv0[2 * v + 1]);
    }
    if (!uv1.empty()) {
      out->uv1.resize(n);
      for (size_t v = 0; v < n; ++v) out->uv1[v] = glm::vec2(uv1[2 * v], uv1[2 * v + 1]);
    }
    if (!col0.empty()) {
      out->color0.resize(n);
      for (size_t v = 0; v < n; ++v) out->color0[v] = glm::vec3(col0[3 * v], col0[3 * v + 1], col0[3 * v + 2]);
    }
    // Default material: white diffuse (glTF's default, minus the metal).
    if (gp.material >= int(model.materials.size())) return Status::error(where + ": names material " + std::to_string(gp.material) + ", which does not exist");
    out->material = gp.material >= 0 ? gp.material : int(model.materials.size());
    return Status();
  }

  static glm::dmat4 local_matrix(const tinygltf::Node& n) {
    if (n.matrix.size() == 16) return glm::make_mat4(n.matrix.data());
    glm::dmat4 m(1.0);
    if (n.translation.size() == 3) m = glm::translate(m, glm::dvec3(n.translation[0], n.translation[1], n.translation[2]));
    if (n.rotation.size() == 4) m *= glm::mat4_cast(glm::dquat(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]));
    if (n.scale.size() == 3) m = glm::scale(m, glm::dvec3(n.scale[0], n.scale[1], n.scale[2]));
    return m;
  }

  Status visit(int node, const glm::dmat4& parent, std::vector<int>& mesh_users, std::set<int>& on_path) {
    if (node < 0 || node >= int(model.nodes.size())) return Status::error(path + ": node " + std::to_string(node) + " does not exist");
    if (on_path.count(node)) return Status::error(path + ": node " + std::to_string(node) + " is its own ancestor");
    on_path.insert(node);
    const tinygltf::Node& n = model.nodes[node];
    const std::string nw = path + ": node '" + n.name + "' (" + std::to_string(node) + ")";
    // glTF 3.5.2: the matrix an affine one, the rotation a unit quaternion (a
    // matrix beside TRS is refused before tinygltf, which keeps one of them).
    if (n.matrix.size() == 16 && (n.matrix[3] != 0.0 || n.matrix[7] != 0.0 || n.matrix[11] != 0.0 || n.matrix[15] != 1.0))
      return Status::error(nw + "'s matrix is not an affine transform (its last row must be 0 0 0 1)");
    if (n.rotation.size() == 4) {
      double len = std::sqrt(n.rotation[0] * n.rotation[0] + n.rotation[1] * n.rotation[1] + n.rotation[2] * n.rotation[2] +
                             n.rotation[3] * n.rotation[3]);
      if (!(std::fabs(len - 1.0) <= 1e-5))
        return Status::error(nw + "'s rotation is not a unit quaternion (length " + std::to_string(len) + ")");
    }
    glm::dmat4 world = parent * local_matrix(n);
    if (n.mesh >= 0) {
      if (n.mesh >= int(model.meshes.size())) return Status::error(path + ": node '" + n.name + "' names mesh " + std::to_string(n.mesh) + ", which does not exist");
      const tinygltf::Mesh& gm = model.meshes[n.mesh];
      if (gm.primitives.empty())
        return Status::error(path + ": mesh '" + gm.name + "' (" + std::to_string(n.mesh) + ") has no primitives (glTF requires one)");
      if (n.skin >= 0)
        return Status::error(nw + " draws its mesh skinned; lumitex bakes static geometry (apply the pose before exporting)");
      const std::vector<double>& weights = !n.weights.empty() ? n.weights : gm.weights;
      bool morphed = false;
      for (const auto& p : gm.primitives) morphed = morphed || !p.targets.empty();
      for (double w : weights)
        if (morphed && w != 0.0)
          return Status::error(nw + " shows its mesh with morph-target weights that are not zero; lumitex bakes the "
                               "mesh as it is stored (apply the shape keys before exporting)");
      if (mesh_users[n.mesh] >= 0)
        return Status::error(path + ": mesh '" + model.meshes[n.mesh].name + "' (" + std::to_string(n.mesh) + ") is used by nodes " +
                             std::to_string(mesh_users[n.mesh]) + " and " + std::to_string(node) +
                             "; its illuminance belongs to one placement, so each placement needs its own mesh");
      mesh_users[n.mesh] = node;
      bool mirrored = glm::determinant(glm::dmat3(world)) < 0;
      for (int p = 0; p < int(model.meshes[n.mesh].primitives.size()); ++p) {
        Primitive prim;
        bool skipped;
        LUMITEX_RETURN_IF_ERROR(read_primitive(n.mesh, p, int(scene.nodes.size()), world, mirrored, &prim, &skipped));
        if (!skipped) scene.primitives.push_back(std::move(prim));
      }
    }
    if (n.camera >= 0 && n.camera < int(model.cameras.size())) {
      const tinygltf::Camera& gc = model.cameras[n.camera];
      Camera c;
      c.name = gc.name.empty() ? n.name : gc.name;
      c.node = int(scene.nodes.size());
      c.world = world;
      c.perspective = gc.type != "orthographic";
      if (c.perspective) { c.yfov_rad = gc.perspective.yfov; c.aspect = gc.perspective.aspectRatio; c.znear = gc.perspective.znear; c.zfar = gc.perspective.zfar; }
      else { c.xmag = gc.orthographic.xmag; c.ymag = gc.orthographic.ymag; c.znear = gc.orthographic.znear; c.zfar = gc.orthographic.zfar; }
      scene.cameras.push_back(c);
    }
    scene.nodes.push_back(Node{n.name.empty() ? "node " + std::to_string(node) : n.name});
    for (int child : n.children) LUMITEX_RETURN_IF_ERROR(visit(child, world, mesh_users, on_path));
    on_path.erase(node);
    return Status();
  }
};

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(),
                                                 [](char a, char b) { return std::tolower(a) == std::tolower(b); });
}

}  // namespace


StatusOr<Scene> read_gltf(const std::string& path, const ReadOptions& opt) {
  if (!ends_with(path, ".glb") && !ends_with(path, ".gltf")) return Status::error(path + ": not a .gltf or .glb file");
  // A regular file is read in one call (the paper scene's JSON is 11 MB, which
  // a byte-wise iterator copied through a vector grown by doubling); anything
  // else as a stream, so that an empty or unreadable one is told as before.
  std::vector<uint8_t> bytes;
  if (!read_file(path, &bytes)) {
    bytes.clear();
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))  // a stream read of it throws
      return Status::error(path + ": is a folder, not a file");
    std::ifstream f(path, std::ios::binary);
    if (!f) return Status::error(path + ": cannot be opened");
    bytes.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  std::string dir = path.find('/') == std::string::npos ? std::string(".") : path.substr(0, path.rfind('/'));
  return read_gltf_memory(bytes.data(), bytes.size(), path, dir, opt);
}

StatusOr<Scene> read_gltf_memory(const uint8_t* data, size_t size, const std::string& path, const std::string& dir,
                                 const ReadOptions& opt) {
  Reader r;
  r.path = path;
  r.dir = dir;
  r.scene.source = path;
  r.max_memory = opt.max_memory_bytes;
  r.opt = opt;
  if (size == 0) return Status::error(path + ": the file is empty");
  if (size >= 8 && std::memcmp(data, "glTF", 4) == 0) {
    uint32_t version;
    std::memcpy(&version, data + 4, 4);
    if (version != 2)
      return Status::error(path + ": glb container version " + std::to_string(version) + "; lumitex reads glTF 2.0 (version 2)");
  }
  std::vector<uint8_t> rewritten;
  {  // the prescan's JSON tree is freed before tinygltf builds its own, which reuses the memory
    nlohmann::json doc = nlohmann::json::parse(prescan::json_text(data, size), nullptr, false);
    LUMITEX_RETURN_IF_ERROR(prescan::check_declarations(path, doc, prescan::glb_bin_bytes(data, size), opt));
    if (prescan::move_draco_indices(data, size, doc, &rewritten)) {
      data = rewritten.data();
      size = rewritten.size();
    }
  }
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(keep_image_bytes, nullptr);
  // tinygltf percent-decodes a buffer's uri once before it opens the file
  // ("a%2541.bin" is the file "a%41.bin"); its ExpandFilePath leaves the
  // path as it is.
  std::string err, warn;
  bool ok = false;
  try {
    if (size >= 4 && std::memcmp(data, "glTF", 4) == 0)
      ok = loader.LoadBinaryFromMemory(&r.model, &err, &warn, data, unsigned(size), dir);
    else
      ok = loader.LoadASCIIFromString(&r.model, &err, &warn, reinterpret_cast<const char*>(data), unsigned(size), dir);
  } catch (const std::exception& e) {
    return Status::error(path + ": cannot be parsed: " + e.what());
  }
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    return Status::error(path + ": cannot be read as glTF 2.0: " + (err.empty() ? "unknown error" : err));
  }
  if (r.model.asset.version.rfind("2.", 0) != 0)
    return Status::error(path + ": asset version '" + r.model.asset.version + "'; lumitex reads glTF 2.0");
  static const std::set<std::string> supported = {"KHR_draco_mesh_compression", "KHR_materials_emissive_strength",
                                                  "KHR_materials_diffuse_transmission", "KHR_materials_unlit"};
  for (const std::string& ext : r.model.extensionsRequired)
    if (!supported.count(ext) && !(opt.shown_output && ext == "EXT_texture_webp")) return Status::error(path + ": requires extension " + ext + ", which lumitex does not support");

  std::vector<int> roots;
  int sc = r.model.defaultScene >= 0 ? r.model.defaultScene : (r.model.scenes.empty() ? -1 : 0);
  if (sc >= int(r.model.scenes.size())) return Status::error(path + ": the default scene does not exist");
  if (sc >= 0) roots = r.model.scenes[sc].nodes;
  else {
    std::vector<bool> child(r.model.nodes.size(), false);
    for (const auto& n : r.model.nodes)
      for (int c : n.children) if (c >= 0 && c < int(child.size())) child[c] = true;
    for (int i = 0; i < int(r.model.nodes.size()); ++i) if (!child[i]) roots.push_back(i);
  }
  // glTF 3.5.3: a node has at most one parent, and a scene lists root nodes only.
  {
    std::vector<int> parent(r.model.nodes.size(), -1);
    for (int i = 0; i < int(r.model.nodes.size()); ++i)
      for (int c : r.model.nodes[i].children) {
        if (c < 0 || c >= int(parent.size())) continue;  // visit() names it
        if (parent[c] >= 0 && parent[c] != i)
          return Status::error(path + ": node " + std::to_string(c) + " is a child of nodes " + std::to_string(parent[c]) +
                               " and " + std::to_string(i) + "; glTF allows one parent");
        parent[c] = i;
      }
    for (int n : roots)
      if (n >= 0 && n < int(parent.size()) && parent[n] >= 0)
        return Status::error(path + ": the scene lists node " + std::to_string(n) + ", which is a child of node " +
                             std::to_string(parent[n]) + "; a scene lists root nodes only");
  }
  std::vector<int> mesh_users(r.model.meshes.size(), -1);
  std::set<int> on_path;
  for (int n : roots) LUMITEX_RETURN_IF_ERROR(r.visit(n, glm::dmat4(1.0), mesh_users, on_path));
  if (r.scene.primitives.empty()) return Status::error(path + ": the scene has no triangles");

  r.scene.materials.resize(r.model.materials.size() + 1);
  for (int m = 0; m < int(r.model.materials.size()); ++m) LUMITEX_RETURN_IF_ERROR(r.read_material(m, &r.scene.materials[m]));
  r.scene.materials.back().name = "default";
  LUMITEX_RETURN_IF_ERROR(r.decode_textures());
  // Every file the input consists of, so that no output may replace one.
  r.scene.input_files.push_back(path);
  for (const auto& b : r.model.buffers)
    if (std::string f = external_file(dir, b.uri); !f.empty()) r.scene.input_files.push_back(f);
  for (const auto& im : r.model.images)
    if (std::string f = external_file(dir, im.uri); !f.empty()) r.scene.input_files.push_back(f);
  LUMITEX_RETURN_IF_ERROR(validate_scene(r.scene));
  return std::move(r.scene);  // not a copy: the scene holds every texture and vertex
}

}  // namespace lumitex
