#include "formats/image_io.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "exporter/tonemap.h"

namespace lumitex {

using namespace OIIO;

static const char* format_by_content(const std::vector<uint8_t>& b) {
  if (b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return "png";
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "jpeg";
  if (b.size() >= 12 && b[0] == 'R' && b[1] == 'I' && b[2] == 'F' && b[3] == 'F' && b[8] == 'W' && b[9] == 'E') return "webp";
  return nullptr;
}

StatusOr<TextureLevel> decode_image(const std::string& name, const std::vector<uint8_t>& bytes, bool srgb, uint64_t max_bytes) {
  const char* fmt = format_by_content(bytes);
  if (!fmt) return Status::error("image '" + name + "' is not a PNG, JPEG or WebP image (" + std::to_string(bytes.size()) + " bytes)");
  Filesystem::IOMemReader mem(bytes.data(), bytes.size());
  // The ioproxy route needs a file name whose extension names the format.
  std::string fake = std::string("image.") + fmt;
  auto in = ImageInput::open(fake, nullptr, &mem);
  if (!in) return Status::error("image '" + name + "' cannot be decoded as " + fmt + ": " + OIIO::geterror());
  const ImageSpec spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
    return Status::error("image '" + name + "' has no pixels");
  double need = double(spec.width) * spec.height * (sizeof(glm::vec4) * 4.0 / 3.0 + spec.nchannels * 4.0);
  if (need > double(max_bytes)) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "image '%s' (%d x %d) would need %.2f GiB decoded, more than --max-memory (%.2f GiB)", name.c_str(),
                  spec.width, spec.height, need / double(1 << 30), double(max_bytes) / double(1 << 30));
    return Status::error(buf);
  }
  std::vector<float> px(size_t(spec.width) * spec.height * spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, TypeDesc::FLOAT, px.data()))
    return Status::error("image '" + name + "' cannot be decoded: " + in->geterror());
  in->close();
  TextureLevel lv;
  lv.width = spec.width;
  lv.height = spec.height;
  lv.texels.resize(size_t(spec.width) * spec.height);
  const int nc = spec.nchannels;
  for (size_t i = 0; i < lv.texels.size(); ++i) {
    const float* p = &px[i * nc];
    glm::vec4 v;
    if (nc >= 3) v = glm::vec4(p[0], p[1], p[2], nc >= 4 ? p[3] : 1.0f);
    else v = glm::vec4(p[0], p[0], p[0], nc == 2 ? p[1] : 1.0f);
    if (srgb)
      for (int c = 0; c < 3; ++c) v[c] = SrgbEncoder::linear_from_srgb(v[c]);
    lv.texels[i] = v;
  }
  return lv;
}

Status write_png_rgb(const std::string& path, int w, int h, const uint8_t* rgb, const PngOptions& o) {
  auto out = ImageOutput::create(path);
  if (!out) return Status::error(path + ": cannot create a PNG writer (" + OIIO::geterror() + ")");
  ImageSpec spec(w, h, 3, TypeDesc::UINT8);
  spec.attribute("png:compressionLevel", o.compression_level);
  if (o.filter) spec.attribute("png:filter", o.filter);
  spec.attribute("oiio:ColorSpace", "sRGB");
  spec.attribute("Software", "lumitex");
  if (!out->open(path, spec)) return Status::error(path + ": cannot open for writing: " + out->geterror());
  if (!out->write_image(TypeDesc::UINT8, rgb)) return Status::error(path + ": write failed: " + out->geterror());
  if (!out->close()) return Status::error(path + ": close failed: " + out->geterror());
  return Status();
}

const char* image_extension(ImageFormat f) {
  return f == ImageFormat::Png ? "png" : f == ImageFormat::Jpeg ? "jpg" : "webp";
}
const char* image_mime(ImageFormat f) {
  return f == ImageFormat::Png ? "image/png" : f == ImageFormat::Jpeg ? "image/jpeg" : "image/webp";
}

Status write_image_rgb(const std::string& path, int w, int h, const uint8_t* rgb, const ImageWriteOptions& o) {
  if (o.format == ImageFormat::Png) return write_png_rgb(path, w, h, rgb, o.png);
  auto out = ImageOutput::create(image_extension(o.format));
  if (!out) return Status::error(path + ": cannot create a " + image_extension(o.format) + " writer (" + OIIO::geterror() + ")");
  ImageSpec spec(w, h, 3, TypeDesc::UINT8);
  spec.attribute("Compression", std::string(o.format == ImageFormat::Jpeg ? "jpeg:" : "webp:") + std::to_string(o.quality));
  spec.attribute("oiio:ColorSpace", "sRGB");
  if (!out->open(path, spec)) return Status::error(path + ": cannot open for writing: " + out->geterror());
  if (!out->write_image(TypeDesc::UINT8, rgb)) return Status::error(path + ": write failed: " + out->geterror());
  if (!out->close()) return Status::error(path + ": close failed: " + out->geterror());
  return Status();
}

StatusOr<std::vector<uint8_t>> encode_png(int w, int h, int channels, const uint8_t* px) {
  std::vector<unsigned char> bytes;
  Filesystem::IOVecOutput vec(bytes);
  auto out = ImageOutput::create("png");
  if (!out || !out->set_ioproxy(&vec)) return Status::error("cannot create an in-memory PNG writer");
  ImageSpec spec(w, h, channels, TypeDesc::UINT8);
  spec.attribute("png:compressionLevel", 6);
  if (!out->open("memory.png", spec) || !out->write_image(TypeDesc::UINT8, px) || !out->close())
    return Status::error("PNG encode failed: " + out->geterror());
  return std::vector<uint8_t>(bytes.begin(), bytes.end());
}

StatusOr<std::vector<uint8_t>> encode_png_rgb(int w, int h, const uint8_t* rgb) { return encode_png(w, h, 3, rgb); }

StatusOr<RgbImage> read_image_rgb8(const std::string& path) {
  auto in = ImageInput::open(path);
  if (!in) return Status::error(path + ": cannot open image (" + OIIO::geterror() + ")");
  const ImageSpec& spec = in->spec();
  RgbImage img;
  img.width = spec.width;
  img.height = spec.height;
  std::vector<uint8_t> px(size_t(spec.width) * spec.height * spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, TypeDesc::UINT8, px.data()))
    return Status::error(path + ": cannot read image: " + in->geterror());
  img.pixels.resize(size_t(spec.width) * spec.height * 3);
  for (size_t i = 0; i < size_t(spec.width) * spec.height; ++i)
    for (int c = 0; c < 3; ++c) img.pixels[i * 3 + c] = px[i * spec.nchannels + std::min(c, spec.nchannels - 1)];
  return img;
}

StatusOr<FloatRgbImage> read_image_rgb_float(const std::string& path, uint64_t max_pixels) {
  auto in = ImageInput::open(path);
  if (!in) return Status::error(path + ": cannot open image (" + OIIO::geterror() + ")");
  const ImageSpec& spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) return Status::error(path + ": image has no pixels");
  if (uint64_t(spec.width) * uint64_t(spec.height) > max_pixels)
    return Status::error(path + ": image is " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                         ", more than " + std::to_string(max_pixels) + " pixels");
  const int nc = spec.nchannels;
  std::vector<float> px(size_t(spec.width) * spec.height * nc);
  if (!in->read_image(0, 0, 0, nc, TypeDesc::FLOAT, px.data()))
    return Status::error(path + ": cannot read image: " + in->geterror());
  FloatRgbImage img;
  img.width = spec.width;
  img.height = spec.height;
  img.pixels.resize(size_t(spec.width) * spec.height);
  const int colour = nc >= 3 ? 3 : 1;
  for (size_t i = 0; i < img.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) img.pixels[i][c] = px[i * nc + (colour == 3 ? c : 0)];
  return img;
}

}  // namespace lumitex
