// libextern_draco.so, the decoding interface Blender's glTF importer loads with
// ctypes: called here through dlopen exactly as the importer calls it, on a mesh
// lumitex's own encoder wrote, and compared with what was encoded.
#include <dlfcn.h>

#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "formats/draco_codec.h"

using namespace lumitex;

namespace {

struct Lib {
  void* handle = nullptr;
  void* (*create)() = nullptr;
  void (*release)(void*) = nullptr;
  bool (*decode)(void*, const void*, size_t) = nullptr;
  uint32_t (*vertex_count)(void*) = nullptr;
  uint32_t (*index_count)(void*) = nullptr;
  bool (*is_normalized)(void*, uint32_t) = nullptr;
  bool (*read_attribute)(void*, uint32_t, size_t, const char*) = nullptr;
  size_t (*attribute_bytes)(void*, uint32_t) = nullptr;
  void (*copy_attribute)(void*, uint32_t, void*) = nullptr;
  bool (*read_indices)(void*, size_t) = nullptr;
  size_t (*indices_bytes)(void*) = nullptr;
  void (*copy_indices)(void*, void*) = nullptr;

  Lib() {
    handle = dlopen(LUMITEX_EXTERN_DRACO, RTLD_NOW | RTLD_LOCAL);
    if (!handle) return;
    auto get = [&](auto& fn, const char* name) { fn = reinterpret_cast<std::decay_t<decltype(fn)>>(dlsym(handle, name)); };
    get(create, "decoderCreate");
    get(release, "decoderRelease");
    get(decode, "decoderDecode");
    get(vertex_count, "decoderGetVertexCount");
    get(index_count, "decoderGetIndexCount");
    get(is_normalized, "decoderAttributeIsNormalized");
    get(read_attribute, "decoderReadAttribute");
    get(attribute_bytes, "decoderGetAttributeByteLength");
    get(copy_attribute, "decoderCopyAttribute");
    get(read_indices, "decoderReadIndices");
    get(indices_bytes, "decoderGetIndicesByteLength");
    get(copy_indices, "decoderCopyIndices");
  }
  ~Lib() { if (handle) dlclose(handle); }
  bool complete() const {
    return handle && create && release && decode && vertex_count && index_count && is_normalized && read_attribute &&
           attribute_bytes && copy_attribute && read_indices && indices_bytes && copy_indices;
  }
};

// A grid of n x n quads with jittered heights, so Draco has real work to do.
TexturedMesh grid(int n) {
  TexturedMesh m;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> jitter(-0.01f, 0.01f);
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) {
      m.positions.emplace_back(float(x) * 0.1f, jitter(rng), float(y) * 0.1f);
      m.uv.emplace_back(float(x) / float(n), float(y) / float(n));
    }
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      uint32_t a = uint32_t(y * (n + 1) + x), b = a + 1, c = a + uint32_t(n + 1), d = c + 1;
      m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
    }
  return m;
}

constexpr size_t kUnsignedByte = 5121, kUnsignedShort = 5123, kUnsignedInt = 5125, kFloat = 5126;

}  // namespace

TEST(ExternDraco, ExportsEveryFunctionTheBlenderImporterCalls) {
  Lib lib;
  ASSERT_NE(lib.handle, nullptr) << dlerror();
  EXPECT_TRUE(lib.complete());
}

TEST(ExternDraco, DecodesWhatLumitexEncodedAsTheImporterReadsIt) {
  Lib lib;
  ASSERT_TRUE(lib.complete());
  TexturedMesh original = grid(24);  // 625 vertices: needs 16-bit indices
  StatusOr<DracoEncoded> enc = draco_encode(original, DracoSettings{});
  ASSERT_TRUE(enc.ok()) << enc.status().message();
  const DracoEncoded& e = enc.value();

  void* d = lib.create();
  ASSERT_TRUE(lib.decode(d, e.bytes.data(), e.bytes.size()));
  const uint32_t verts = lib.vertex_count(d);
  EXPECT_EQ(lib.index_count(d), original.indices.size());
  EXPECT_FALSE(lib.is_normalized(d, uint32_t(e.position_id)));

  // Indices as the importer asks for them: the accessor's component type.
  ASSERT_FALSE(lib.read_indices(d, kUnsignedByte)) << "625 vertices do not fit 8-bit indices";
  ASSERT_TRUE(lib.read_indices(d, kUnsignedShort));
  ASSERT_EQ(lib.indices_bytes(d), original.indices.size() * 2);
  std::vector<uint16_t> idx16(original.indices.size());
  lib.copy_indices(d, idx16.data());
  ASSERT_TRUE(lib.read_indices(d, kUnsignedInt));
  ASSERT_EQ(lib.indices_bytes(d), original.indices.size() * 4);
  TexturedMesh decoded;
  decoded.indices.resize(original.indices.size());
  lib.copy_indices(d, decoded.indices.data());
  for (size_t i = 0; i < idx16.size(); ++i) ASSERT_EQ(uint32_t(idx16[i]), decoded.indices[i]);
  for (uint32_t i : decoded.indices) ASSERT_LT(i, verts);

  ASSERT_TRUE(lib.read_attribute(d, uint32_t(e.position_id), kFloat, "VEC3"));
  ASSERT_EQ(lib.attribute_bytes(d, uint32_t(e.position_id)), size_t(verts) * 12);
  decoded.positions.resize(verts);
  lib.copy_attribute(d, uint32_t(e.position_id), decoded.positions.data());
  ASSERT_TRUE(lib.read_attribute(d, uint32_t(e.uv_id), kFloat, "VEC2"));
  ASSERT_EQ(lib.attribute_bytes(d, uint32_t(e.uv_id)), size_t(verts) * 8);
  decoded.uv.resize(verts);
  lib.copy_attribute(d, uint32_t(e.uv_id), decoded.uv.data());

  // Same triangles, within the quantisation of 16 bits over a 2.4 m extent.
  DecodeError err = compare_meshes(original, decoded, 1e-4);
  EXPECT_TRUE(err.matched);
  EXPECT_LE(err.position, 1e-4);
  EXPECT_LE(err.uv, 1.0 / (1 << 13));
  // And exactly what Draco's own decoder gives.
  ASSERT_EQ(decoded.positions.size(), e.decoded.positions.size());
  for (size_t i = 0; i < decoded.positions.size(); ++i) {
    ASSERT_EQ(decoded.positions[i], e.decoded.positions[i]) << i;
    ASSERT_EQ(decoded.uv[i], e.decoded.uv[i]) << i;
  }
  EXPECT_EQ(decoded.indices, e.decoded.indices);

  // Requests the importer could make and that must fail cleanly.
  EXPECT_FALSE(lib.read_attribute(d, 99, kFloat, "VEC3")) << "no attribute with that id";
  EXPECT_FALSE(lib.read_attribute(d, uint32_t(e.position_id), kFloat, "VEC7")) << "no such accessor type";
  EXPECT_FALSE(lib.read_attribute(d, uint32_t(e.position_id), 1234, "VEC3")) << "no such component type";
  EXPECT_EQ(lib.attribute_bytes(d, 99), 0u);
  lib.release(d);
}

TEST(ExternDraco, RefusesGarbageAndNullWithoutCrashing) {
  Lib lib;
  ASSERT_TRUE(lib.complete());
  void* d = lib.create();
  const char junk[] = "DRACO but not really a Draco mesh at all";
  EXPECT_FALSE(lib.decode(d, junk, sizeof junk));
  EXPECT_EQ(lib.vertex_count(d), 0u);
  EXPECT_EQ(lib.index_count(d), 0u);
  EXPECT_FALSE(lib.read_indices(d, kUnsignedInt));
  EXPECT_FALSE(lib.read_attribute(d, 0, kFloat, "VEC3"));
  EXPECT_EQ(lib.indices_bytes(d), 0u);
  lib.release(d);
  EXPECT_FALSE(lib.decode(nullptr, junk, sizeof junk));
  EXPECT_EQ(lib.vertex_count(nullptr), 0u);
  lib.release(nullptr);
}
