// libFuzzer target: lumitex's PNG reader (formats/png_codec.cpp, decode_png)
// on arbitrary bytes, as a texture or a file `lumitex measure` reads may hold
// them. Images over 16 M pixels are refused the way --max-memory refuses them.
// Seeds: tests/fuzz/seeds_png/.
#include "formats/png_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  lumitex::PngPixels px;
  const std::string e = lumitex::decode_png(data, size, [](int w, int h, int) {
    return double(w) * double(h) > double(1 << 24) ? std::string("too large") : std::string();
  }, &px);
  size_t sum = 0;
  if (e.empty())
    for (size_t i = 0; i < px.rgba8.size(); i += 97) sum += px.rgba8[i];  // every sample was written
  return int(sum & 0);
}
