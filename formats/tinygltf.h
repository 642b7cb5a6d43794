// tinygltf with lumitex's configuration; every file that uses tinygltf includes
// this instead of <tiny_gltf.h>, so the class layout agrees everywhere. Images are
// decoded by formats/image_io.cpp, not by tinygltf's stb copy.
// KHR_draco_mesh_compression is decoded by formats/gltf_reader.cpp itself, not
// by tinygltf: tinygltf 2.7's Draco path indexes buffer views, buffers and
// accessors without checking them, dereferences a missing attribute id, and
// ignores a failed decode (read in its source: Debian 12's 2.7.0).
#pragma once
#define TINYGLTF_NO_STB_IMAGE
// Image files are not read by tinygltf (which reads them one after the other
// while parsing, into buffers kept until every texture is decoded): it keeps
// their URI, and formats/gltf_reader.cpp reads each file in the parallel
// decode, freeing it after. Embedded images (data URIs, buffer views) still come
// through tinygltf's image callback.
#define TINYGLTF_NO_EXTERNAL_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#include <tiny_gltf.h>
