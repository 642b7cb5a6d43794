// What the fuzz targets share: an empty folder for external URIs to resolve in
// (so no fuzz input reads the machine's files), read options that keep a run
// within libFuzzer's memory limit, and the glb that wraps a Draco target's bytes.
#pragma once
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "exporter/pipeline.h"
#include "formats/gltf_reader.h"

namespace lumitex::fuzz {

inline lumitex::StatusOr<lumitex::Scene> read(const uint8_t* data, size_t size) {
  static const std::string dir = [] {
    auto d = std::filesystem::temp_directory_path() / "lumitex_fuzz_empty";
    std::filesystem::create_directories(d);
    return d.string();
  }();
  lumitex::ReadOptions opt;
  opt.max_memory_bytes = uint64_t(256) << 20;
  return lumitex::read_gltf_memory(data, size, "fuzz-input", dir, opt);
}

// The bake the export targets run: small atlases, densities capped, one thread.
inline lumitex::ExportSettings small_bake(size_t stats_samples) {
  lumitex::ExportSettings st;
  st.pack.atlas_size = 64;
  st.pack.gutter = 1;
  st.density.max_texels_per_metre = 64;
  st.stats_samples = stats_samples;
  st.threads = 1;
  return st;
}

// fuzz_draco's input as a glb: a 4-byte header (the accessors' vertex count,
// the index count / 3, POSITION's and _ILLUMINANCE_FRONT's Draco attribute ids)
// and the rest as the bufferView KHR_draco_mesh_compression decodes, in a scene
// that is otherwise valid. What varies is what a Draco decoder is handed.
inline std::vector<uint8_t> draco_glb(const uint8_t* data, size_t size) {
  uint8_t h[4] = {3, 1, 0, 1};
  if (size >= 4) {
    std::memcpy(h, data, 4);
    data += 4;
    size -= 4;
  } else {
    size = 0;
  }
  const int vertices = h[0] + 1, triangles = h[1] + 1, pos_id = h[2] % 8, ill_id = h[3] % 8;
  const size_t padded = (size + 3) & ~size_t(3);
  std::string j = std::string("{\"asset\":{\"version\":\"2.0\"},\"extensionsUsed\":[\"KHR_draco_mesh_compression\"],") +
                  "\"extensionsRequired\":[\"KHR_draco_mesh_compression\"],\"scene\":0,\"scenes\":[{\"nodes\":[0]}]," +
                  "\"nodes\":[{\"mesh\":0,\"name\":\"n\"}],\"buffers\":[{\"byteLength\":" + std::to_string(padded) + "}]," +
                  "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":" + std::to_string(size) + "}]," +
                  "\"accessors\":[{\"componentType\":5126,\"type\":\"VEC3\",\"count\":" + std::to_string(vertices) +
                  ",\"min\":[0,0,0],\"max\":[1,1,1]},{\"componentType\":5126,\"type\":\"VEC3\",\"count\":" +
                  std::to_string(vertices) + "},{\"componentType\":5125,\"type\":\"SCALAR\",\"count\":" +
                  std::to_string(3 * triangles) + "}],\"meshes\":[{\"name\":\"m\",\"primitives\":[{\"attributes\":" +
                  "{\"POSITION\":0,\"_ILLUMINANCE_FRONT\":1},\"indices\":2,\"mode\":4,\"extensions\":" +
                  "{\"KHR_draco_mesh_compression\":{\"bufferView\":0,\"attributes\":{\"POSITION\":" + std::to_string(pos_id) +
                  ",\"_ILLUMINANCE_FRONT\":" + std::to_string(ill_id) + "}}}}]}]}";
  while (j.size() % 4) j += ' ';
  std::vector<uint8_t> out;
  auto u32 = [&](uint32_t v) { for (int k = 0; k < 4; ++k) out.push_back(uint8_t(v >> (8 * k))); };
  u32(0x46546C67);
  u32(2);
  u32(uint32_t(12 + 8 + j.size() + 8 + padded));
  u32(uint32_t(j.size()));
  u32(0x4E4F534A);
  out.insert(out.end(), j.begin(), j.end());
  u32(uint32_t(padded));
  u32(0x004E4942);
  out.insert(out.end(), data, data + size);
  out.resize(out.size() + (padded - size), 0);
  return out;
}

}  // namespace lumitex::fuzz
