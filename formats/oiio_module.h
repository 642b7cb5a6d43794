// The one place OpenImageIO is called: a module (liblumitex_oiio.so) that
// formats/image_io.cpp loads with dlopen the first time an image has to be read
// or written in a format lumitex does not encode itself. OpenImageIO's Debian
// build pulls in about 250 shared libraries (OpenCV, GDAL, FFmpeg, ...), whose
// loading took 0.4 s of every lumitex process; an export of an untextured scene
// to PNG atlases now never pays for it. docs/ENGINE.md, "Images".
//
// The interface is plain data and function pointers, versioned, so a stale
// module next to a newer binary is refused with a message instead of crashing.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace lumitex {

struct OiioPixels {
  int width = 0, height = 0, channels = 0;
  std::vector<float> f32;    // filled when reading as float
  std::vector<uint8_t> u8;   // filled when reading as 8-bit
};

// Where an image comes from: a file, or encoded bytes whose format name
// ("png", "jpeg", "webp") picks the decoder.
struct OiioSource {
  std::string path;
  const uint8_t* bytes = nullptr;
  size_t size = 0;
  const char* format = nullptr;
};

// Called with the image's size before its pixels are decoded; a message
// refuses the image (e.g. too large). Empty string: go on.
using OiioSizeCheck = std::function<std::string(int width, int height, int channels)>;

struct OiioModule {
  int abi;  // kOiioModuleAbi
  // Reads the first subimage's pixels as float (as_float) or 8-bit. Returns an
  // empty string or the error message.
  std::string (*read)(const OiioSource& source, bool as_float, const OiioSizeCheck& check, OiioPixels* out);
  // Writes 8-bit pixels to `path`, format by extension ("jpg", "webp", "png"),
  // with OpenImageIO's "Compression" attribute (e.g. "jpeg:90"; may be empty).
  std::string (*write)(const std::string& path, int width, int height, int channels, const uint8_t* pixels,
                       const std::string& compression);
};

constexpr int kOiioModuleAbi = 1;
constexpr const char* kOiioModuleFile = "liblumitex_oiio.so";
constexpr const char* kOiioModuleSymbol = "lumitex_oiio_module";

}  // namespace lumitex

extern "C" const lumitex::OiioModule* lumitex_oiio_module();
