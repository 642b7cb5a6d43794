// liblumitex_oiio.so: OpenImageIO behind formats/oiio_module.h's interface.
#include "formats/oiio_module.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <memory>

namespace lumitex {
namespace {

using namespace OIIO;

std::string read(const OiioSource& src, bool as_float, const OiioSizeCheck& check, OiioPixels* out) {
  std::unique_ptr<Filesystem::IOMemReader> mem;
  std::unique_ptr<ImageInput> in;
  // Colour as stored, not multiplied by alpha (OpenImageIO's default): glTF's
  // and VRML's textures are unassociated, and a texture's alpha can be its ktd.
  ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  if (src.bytes) {
    mem = std::make_unique<Filesystem::IOMemReader>(const_cast<uint8_t*>(src.bytes), src.size);
    // The ioproxy route needs a file name whose extension names the format.
    void* proxy = mem.get();
    config.attribute("oiio:ioproxy", TypeDesc::PTR, &proxy);
    in = ImageInput::open(std::string("image.") + src.format, &config, mem.get());
  } else {
    in = ImageInput::open(src.path, &config);
  }
  if (!in) return "cannot open image (" + OIIO::geterror() + ")";
  const ImageSpec spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) return "image has no pixels";
  if (check) {
    std::string refused = check(spec.width, spec.height, spec.nchannels);
    if (!refused.empty()) return refused;
  }
  out->width = spec.width;
  out->height = spec.height;
  out->channels = spec.nchannels;
  const size_t n = size_t(spec.width) * spec.height * spec.nchannels;
  bool ok;
  if (as_float) {
    out->f32.resize(n);
    ok = in->read_image(0, 0, 0, spec.nchannels, TypeDesc::FLOAT, out->f32.data());
  } else {
    out->u8.resize(n);
    ok = in->read_image(0, 0, 0, spec.nchannels, TypeDesc::UINT8, out->u8.data());
  }
  if (!ok) return "cannot read image: " + in->geterror();
  in->close();
  return std::string();
}

std::string write(const std::string& path, int w, int h, int channels, const uint8_t* px, const std::string& compression) {
  auto out = ImageOutput::create(path);
  if (!out) return "cannot create a writer (" + OIIO::geterror() + ")";
  ImageSpec spec(w, h, channels, TypeDesc::UINT8);
  if (!compression.empty()) spec.attribute("Compression", compression);
  spec.attribute("oiio:ColorSpace", "sRGB");
  if (!out->open(path, spec)) return "cannot open for writing: " + out->geterror();
  if (!out->write_image(TypeDesc::UINT8, px)) return "write failed: " + out->geterror();
  if (!out->close()) return "close failed: " + out->geterror();
  return std::string();
}

const OiioModule kModule = {kOiioModuleAbi, read, write};

}  // namespace
}  // namespace lumitex

// Called once, when image_io.cpp loads the module. OpenImageIO runs single-
// threaded: lumitex calls it from its own workers (textures are decoded in
// parallel), so its pool would only add threads, and LeakSanitizer's scan at
// exit crashed on those threads' dynamic TLS (GCC 12, glibc 2.36: `Tracer
// caught signal 11`, exit 1 instead of the process's own code in the ASan pass).
extern "C" __attribute__((visibility("default"))) const lumitex::OiioModule* lumitex_oiio_module() {
  static const bool single = OIIO::attribute("threads", 1);
  (void)single;
  return &lumitex::kModule;
}
