// tinygltf's implementation, compiled once here with Draco enabled (Debian's
// libtinygltf.so is built without it).
#define TINYGLTF_IMPLEMENTATION
#include "formats/tinygltf.h"
