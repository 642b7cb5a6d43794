// tinygltf with lumitex's configuration; every file that uses tinygltf includes
// this instead of <tiny_gltf.h>, so the class layout agrees everywhere. Images are
// decoded by OpenImageIO (formats/image_io.cpp), not by tinygltf's stb copy.
#pragma once
#define TINYGLTF_ENABLE_DRACO
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#include <tiny_gltf.h>
