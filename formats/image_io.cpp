#include "formats/image_io.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>

#include "exporter/tonemap.h"
#include "formats/jpeg_codec.h"
#include "formats/oiio_module.h"
#include "formats/png_codec.h"

namespace lumitex {

namespace {

// The OpenImageIO module, loaded once, on first use: from $LUMITEX_OIIO_MODULE,
// else beside the running executable (where the build puts it), else from the
// loader's search path.
struct Loaded {
  const OiioModule* module = nullptr;
  std::string error;
};

std::string executable_dir() {
  std::error_code ec;
  std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.parent_path().string();
}

Loaded load_module() {
  std::vector<std::string> tried;
  if (const char* env = std::getenv("LUMITEX_OIIO_MODULE"); env && *env) {
    tried.push_back(env);
  } else {
    const std::string dir = executable_dir();
    if (!dir.empty()) tried.push_back(dir + "/" + kOiioModuleFile);
    tried.push_back(kOiioModuleFile);
  }
  std::string why;
  for (const std::string& path : tried) {
    void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!h) {
      why += std::string("\n  ") + dlerror();
      continue;
    }
    auto entry = reinterpret_cast<const OiioModule* (*)()>(dlsym(h, kOiioModuleSymbol));
    const OiioModule* m = entry ? entry() : nullptr;
    if (!m || m->abi != kOiioModuleAbi) {
      why += "\n  " + path + ": not a lumitex " + std::to_string(kOiioModuleAbi) + " image module (rebuild lumitex)";
      continue;
    }
    return {m, ""};
  }
  return {nullptr, std::string("cannot load ") + kOiioModuleFile +
                       ", the OpenImageIO module lumitex reads images and writes JPEG/WebP with (build it with the "
                       "lumitex binary, or point LUMITEX_OIIO_MODULE at it):" + why};
}

StatusOr<const OiioModule*> oiio() {
  static std::once_flag once;
  static Loaded loaded;
  std::call_once(once, [] { loaded = load_module(); });
  if (!loaded.module) return Status::error(loaded.error);
  return loaded.module;
}

const char* format_by_content(const std::vector<uint8_t>& b) {
  // Four bytes of the PNG signature: a damaged rest is the decoder's to report.
  if (b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return "png";
  if (is_jpeg(b.data(), b.size())) return "jpeg";
  if (b.size() >= 12 && b[0] == 'R' && b[1] == 'I' && b[2] == 'F' && b[3] == 'F' && b[8] == 'W' && b[9] == 'E') return "webp";
  return nullptr;
}

}  // namespace

bool encoded_image_size(const std::vector<uint8_t>& bytes, int* width, int* height) {
  if (is_png(bytes.data(), bytes.size())) return png_size(bytes.data(), bytes.size(), width, height);
  if (is_jpeg(bytes.data(), bytes.size())) {
    int nc = 0;
    bool supported = false;
    return jpeg_header(bytes.data(), bytes.size(), width, height, &nc, &supported).empty();
  }
  return false;
}

StatusOr<TextureLevel> decode_image(const std::string& name, const std::vector<uint8_t>& bytes, bool srgb, uint64_t max_bytes,
                                    int reduce) {
  const char* fmt = format_by_content(bytes);
  if (!fmt) return Status::error("image '" + name + "' is not a PNG, JPEG or WebP image (" + std::to_string(bytes.size()) + " bytes)");
  bool too_large = false;
  auto check = [&](int w, int h, int nc) -> std::string {
    double need = double(w) * h * (sizeof(glm::vec4) * 4.0 / 3.0 + nc * 4.0);
    if (need <= double(max_bytes)) return std::string();
    too_large = true;
    char buf[200];
    std::snprintf(buf, sizeof buf, "image '%s' (%d x %d) would need %.2f GiB decoded, more than --max-memory (%.2f GiB)", name.c_str(), w,
                  h, need / double(1 << 30), double(max_bytes) / double(1 << 30));
    return buf;
  };
  TextureLevel lv;
  auto finish = [&](int w, int h) {
    lv.width = w;
    lv.height = h;
    lv.texels.resize(size_t(w) * h);
  };
  // 8-bit samples through a table: the same floats as the sRGB curve per texel.
  float colour[256], alpha[256];
  for (int v = 0; v < 256; ++v) {
    alpha[v] = float(v) * (1.0f / 255.0f);
    colour[v] = srgb ? SrgbEncoder::linear_from_srgb(alpha[v]) : alpha[v];
  }
  if (std::strcmp(fmt, "png") == 0) {
    // PNG, the common texture format, needs no OpenImageIO.
    PngPixels px;
    std::string err = decode_png(bytes.data(), bytes.size(), check, &px);
    if (too_large) return Status::error(err);
    if (!err.empty()) return Status::error("image '" + name + "' cannot be decoded as png: " + err);
    auto texel = [&](size_t i) {
      if (!px.sixteen_bit) {
        const uint8_t* p = &px.rgba8[4 * i];
        return glm::vec4(colour[p[0]], colour[p[1]], colour[p[2]], alpha[p[3]]);
      }
      glm::vec4 v;
      for (int c = 0; c < 4; ++c) v[c] = float(px.rgba16[4 * i + c]) * (1.0f / 65535.0f);
      if (srgb)
        for (int c = 0; c < 3; ++c) v[c] = SrgbEncoder::linear_from_srgb(v[c]);
      return v;
    };
    const int r = reduce > 0 && reduce < 16 && px.width % (1 << reduce) == 0 && px.height % (1 << reduce) == 0 ? reduce : 0;
    if (r == 0) {
      finish(px.width, px.height);
      for (size_t i = 0; i < lv.texels.size(); ++i) lv.texels[i] = texel(i);
      return lv;
    }
    // Level r straight from bands of 2^r rows: never the full-size floats.
    // The band's first halving is taken from the samples as they are read,
    // the rest by halve_level (both through box_average: the same floats as
    // the whole image's chain).
    finish(px.width >> r, px.height >> r);
    TextureLevel band;
    band.width = px.width / 2;
    band.height = 1 << (r - 1);
    band.texels.resize(size_t(band.width) * band.height);
    const size_t sw = size_t(px.width);
    for (int y = 0; y < lv.height; ++y) {
      for (int j = 0; j < band.height; ++j) {
        const size_t top = (size_t(y) * (size_t(1) << r) + 2 * size_t(j)) * sw;
        glm::vec4* out = &band.texels[size_t(j) * band.width];
        for (size_t x = 0; x < size_t(band.width); ++x) {
          const size_t i = top + 2 * x;
          out[x] = box_average(texel(i), texel(i + 1), texel(i + sw), texel(i + sw + 1));
        }
      }
      const TextureLevel* row = &band;
      TextureLevel halved;
      for (int k = 1; k < r; ++k) {
        halved = halve_level(*row);
        row = &halved;
      }
      std::copy(row->texels.begin(), row->texels.end(), lv.texels.begin() + size_t(y) * lv.width);
    }
    return lv;
  }
  if (std::strcmp(fmt, "jpeg") == 0) {
    int w = 0, h = 0, nc = 0;
    bool supported = false;
    std::string err = jpeg_header(bytes.data(), bytes.size(), &w, &h, &nc, &supported);
    if (!err.empty()) return Status::error("image '" + name + "' cannot be decoded as jpeg: " + err);
    if (supported) {
      const int j = std::min(reduce, 3);
      const int r = j > 0 && w % (1 << j) == 0 && h % (1 << j) == 0 ? j : 0;
      std::string refused = check(w >> r, h >> r, nc);
      if (!refused.empty()) return Status::error(refused);
      JpegPixels px;
      err = decode_jpeg(bytes.data(), bytes.size(), r, &px);
      if (!err.empty()) return Status::error("image '" + name + "' cannot be decoded as jpeg: " + err);
      finish(px.width, px.height);
      for (size_t i = 0; i < lv.texels.size(); ++i) {
        const uint8_t* p = &px.samples[i * px.channels];
        lv.texels[i] = px.channels == 1 ? glm::vec4(colour[p[0]], colour[p[0]], colour[p[0]], 1.0f)
                                        : glm::vec4(colour[p[0]], colour[p[1]], colour[p[2]], 1.0f);
      }
      return lv;
    }
  }
  // WebP and CMYK JPEG (8-bit formats) through OpenImageIO.
  StatusOr<const OiioModule*> m = oiio();
  if (!m.ok()) return Status::error("image '" + name + "': " + m.status().message());
  OiioSource src;
  src.bytes = bytes.data();
  src.size = bytes.size();
  src.format = fmt;
  OiioPixels px;
  std::string err = m.value()->read(src, false, check, &px);
  if (too_large) return Status::error(err);
  if (!err.empty()) return Status::error("image '" + name + "' cannot be decoded as " + fmt + ": " + err);
  finish(px.width, px.height);
  const int nc = px.channels;
  for (size_t i = 0; i < lv.texels.size(); ++i) {
    const uint8_t* p = &px.u8[i * nc];
    if (nc >= 3) lv.texels[i] = glm::vec4(colour[p[0]], colour[p[1]], colour[p[2]], nc >= 4 ? alpha[p[3]] : 1.0f);
    else lv.texels[i] = glm::vec4(colour[p[0]], colour[p[0]], colour[p[0]], nc == 2 ? alpha[p[1]] : 1.0f);
  }
  return lv;
}

const char* image_extension(ImageFormat f) {
  return f == ImageFormat::Png ? "png" : f == ImageFormat::Jpeg ? "jpg" : "webp";
}
const char* image_mime(ImageFormat f) {
  return f == ImageFormat::Png ? "image/png" : f == ImageFormat::Jpeg ? "image/jpeg" : "image/webp";
}

Status write_image_rgb(const std::string& path, int w, int h, const uint8_t* rgb, const ImageWriteOptions& o) {
  if (o.format == ImageFormat::Png) return write_png_rgb(path, w, h, rgb, o.png);
  StatusOr<const OiioModule*> m = oiio();
  if (!m.ok()) return Status::error(path + ": " + m.status().message());
  // The output folder's temporary names do not end in the format's extension.
  std::string err = m.value()->write(path, w, h, 3, rgb,
                                     std::string(o.format == ImageFormat::Jpeg ? "jpeg:" : "webp:") + std::to_string(o.quality));
  if (!err.empty()) return Status::error(path + ": " + err);
  return Status();
}

StatusOr<RgbImage> read_image_rgb8(const std::string& path) {
  RgbImage img;
  std::vector<uint8_t> bytes;
  {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    uint8_t head[8];
    const bool png = f && std::fread(head, 1, 8, f) == 8 && is_png(head, 8);
    if (png) {
      std::fseek(f, 0, SEEK_END);
      bytes.resize(size_t(std::ftell(f)));
      std::fseek(f, 0, SEEK_SET);
      if (std::fread(bytes.data(), 1, bytes.size(), f) != bytes.size()) bytes.clear();
    }
    if (f) std::fclose(f);
  }
  if (!bytes.empty()) {
    PngPixels px;
    std::string err = decode_png(bytes.data(), bytes.size(), nullptr, &px);
    if (!err.empty()) return Status::error(path + ": cannot read image: " + err);
    img.width = px.width;
    img.height = px.height;
    img.pixels.resize(size_t(px.width) * px.height * 3);
    for (size_t i = 0; i < size_t(px.width) * px.height; ++i)
      for (int c = 0; c < 3; ++c)
        img.pixels[i * 3 + c] = px.sixteen_bit ? uint8_t((uint32_t(px.rgba16[4 * i + c]) * 255 + 32767) / 65535) : px.rgba8[4 * i + c];
    return img;
  }
  StatusOr<const OiioModule*> m = oiio();
  if (!m.ok()) return Status::error(path + ": " + m.status().message());
  OiioSource src;
  src.path = path;
  OiioPixels px;
  std::string err = m.value()->read(src, false, nullptr, &px);
  if (!err.empty()) return Status::error(path + ": " + err);
  img.width = px.width;
  img.height = px.height;
  const int nc = px.channels;
  img.pixels.resize(size_t(px.width) * px.height * 3);
  for (size_t i = 0; i < size_t(px.width) * px.height; ++i)
    for (int c = 0; c < 3; ++c) img.pixels[i * 3 + c] = px.u8[i * nc + std::min(c, nc - 1)];
  return img;
}

StatusOr<FloatRgbImage> read_image_rgb_float(const std::string& path, uint64_t max_pixels) {
  StatusOr<const OiioModule*> m = oiio();
  if (!m.ok()) return Status::error(path + ": " + m.status().message());
  OiioSource src;
  src.path = path;
  auto check = [&](int w, int h, int) -> std::string {
    if (uint64_t(w) * uint64_t(h) <= max_pixels) return std::string();
    return "image is " + std::to_string(w) + "x" + std::to_string(h) + ", more than " + std::to_string(max_pixels) + " pixels";
  };
  OiioPixels px;
  std::string err = m.value()->read(src, true, check, &px);
  if (!err.empty()) return Status::error(path + ": " + err);
  FloatRgbImage img;
  img.width = px.width;
  img.height = px.height;
  img.pixels.resize(size_t(px.width) * px.height);
  const int nc = px.channels;
  const int colour = nc >= 3 ? 3 : 1;
  for (size_t i = 0; i < img.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) img.pixels[i][c] = px.f32[i * nc + (colour == 3 ? c : 0)];
  return img;
}

}  // namespace lumitex
