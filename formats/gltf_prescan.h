// What the glTF reader checks and rewrites in a file's JSON before tinygltf
// reads it: declarations that would make tinygltf read outside a buffer or the
// input's folder, or allocate beyond --max-memory; Draco primitives' indices;
// percent-encoded uris.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "exporter/status.h"
#include "formats/gltf_reader.h"

namespace lumitex::prescan {

// The JSON of a .gltf or the JSON chunk of a .glb, or empty if there is none.
std::string json_text(const uint8_t* d, size_t n);
// Bytes in a glb's BIN chunk, or -1 if it has none.
int64_t glb_bin_bytes(const uint8_t* d, size_t n);
// Refuses external URIs outside the input's folder, declared sizes beyond the
// memory limit, image buffer views outside their buffers, a node's matrix beside
// TRS. `j` is the parsed JSON (discarded if it did not parse: tinygltf says why).
Status check_declarations(const std::string& path, const nlohmann::json& j, int64_t bin_bytes, const ReadOptions& opt);
// Moves each Draco primitive's indices into its extension (see the .cpp) and
// writes the file with that JSON into `out`; false when nothing moved.
bool move_draco_indices(const uint8_t* d, size_t n, nlohmann::json& j, std::vector<uint8_t>* out);

}  // namespace lumitex::prescan
