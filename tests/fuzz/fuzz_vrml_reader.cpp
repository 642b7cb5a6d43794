// libFuzzer target: the VRML reader `lumitex measure` uses on files a user hands
// it (formats/vrml_reader.cpp), on arbitrary text. Seeds: tests/fuzz/seeds_vrml/.
#include "formats/vrml_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  lumitex::StatusOr<lumitex::VrmlFile> f = lumitex::parse_vrml(std::string(reinterpret_cast<const char*>(data), size), "fuzz");
  size_t n = 0;
  if (f.ok())
    for (const lumitex::VrmlShape& s : f.value().shapes) n += s.coord_index.size() + s.tex_index.size();
  return int(n & 0);
}
