#include "cli/options.h"

#include <cmath>
#include <cstdlib>
#include <functional>
#include <sstream>

namespace lumitex {

namespace {

struct Option {
  const char* name;
  const char* arg;   // nullptr: a flag
  const char* help;
  std::function<Status(CliOptions&, const std::string&)> apply;
};

Status number(const std::string& opt, const std::string& s, double lo, double hi, double* out) {
  char* end = nullptr;
  double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end || !std::isfinite(v) || v < lo || v > hi) {
    std::ostringstream o;
    o << opt << " takes a number in [" << lo << ", " << hi << "], not '" << s << "'";
    return Status::error(o.str());
  }
  *out = v;
  return Status();
}

Status integer(const std::string& opt, const std::string& s, int lo, int hi, int* out) {
  double v;
  LUMITEX_RETURN_IF_ERROR(number(opt, s, lo, hi, &v));
  if (v != std::floor(v)) return Status::error(opt + " takes a whole number, not '" + s + "'");
  *out = int(v);
  return Status();
}

const std::vector<Option>& options() {
  static const std::vector<Option> table = {
      {"-o", "DIR", "output folder (created if needed); required",
       [](CliOptions& o, const std::string& v) { o.output = v; return Status(); }},
      {"--atlas-size", "N", "atlas width and height in texels, 64..16384 (default 2048); the last atlas shrinks to the smallest power of two that holds its charts",
       [](CliOptions& o, const std::string& v) { return integer("--atlas-size", v, 64, 16384, &o.settings.pack.atlas_size); }},
      {"--gutter", "N", "texels each chart keeps around it, filled from its own texels, 0..64 (default 2)",
       [](CliOptions& o, const std::string& v) { return integer("--gutter", v, 0, 64, &o.settings.pack.gutter); }},
      {"--mip-levels", "K", "keep charts apart in a viewer's mip chain at every level where a chart is at least 4 texels wide, down to level K at most, 0..14 (default 14: no limit; 0: the level-0 gutter only)",
       [](CliOptions& o, const std::string& v) { return integer("--mip-levels", v, 0, kMipLevelsMax, &o.settings.pack.mip_levels); }},
      {"--texels-per-metre", "X", "lowest texel density of any chart (default 0: chosen per chart from the scene)",
       [](CliOptions& o, const std::string& v) { return number("--texels-per-metre", v, 0, 1e9, &o.settings.density.min_texels_per_metre); }},
      {"--density-scale", "F", "multiply every chart's automatic density by F (default 1; for speed/error trade-offs)",
       [](CliOptions& o, const std::string& v) { return number("--density-scale", v, 1e-3, 1e3, &o.settings.density.scale); }},
      {"--texture-oversampling", "F",
       "textured charts get F times their textures' own density, 1..4 (default 1.25; at 1 the atlas's resampling blurs their finest detail)",
       [](CliOptions& o, const std::string& v) { return number("--texture-oversampling", v, 1.0, 4.0, &o.settings.density.texture_oversampling); }},
      {"--max-texels-per-metre", "X", "highest texel density of any chart (default 1000); clamps are reported",
       [](CliOptions& o, const std::string& v) { return number("--max-texels-per-metre", v, 1e-6, 1e9, &o.settings.density.max_texels_per_metre); }},
      {"--detail-tolerance", "LEVELS", "error the illumination's reconstruction may have, in 8-bit display levels (default 2); smaller means denser texels",
       [](CliOptions& o, const std::string& v) {
         double l; LUMITEX_RETURN_IF_ERROR(number("--detail-tolerance", v, 0.01, 255, &l));
         o.settings.density.tolerance = l / 255.0; return Status(); }},
      {"--tonemap", "OP", "reinhard (default), ward, linear or aces",
       [](CliOptions& o, const std::string& v) {
         if (!parse_tone_operator(v, &o.settings.tone.op)) return Status::error("--tonemap takes reinhard, ward, linear or aces, not '" + v + "'");
         return Status(); }},
      {"--key", "X", "reinhard/linear/aces: display value of the scene's log-average luminance (default 0.18)",
       [](CliOptions& o, const std::string& v) { return number("--key", v, 1e-6, 100, &o.settings.tone.key); }},
      {"--white", "NITS", "reinhard: luminance shown as display white (default: the scene's maximum)",
       [](CliOptions& o, const std::string& v) { return number("--white", v, 1e-9, 1e15, &o.settings.tone.white_nits); }},
      {"--exposure", "X", "linear/aces: display value per nit (default: key / log-average luminance)",
       [](CliOptions& o, const std::string& v) { return number("--exposure", v, 1e-15, 1e15, &o.settings.tone.exposure); }},
      {"--display-max-nits", "X", "ward: the display's maximum luminance (default 100)",
       [](CliOptions& o, const std::string& v) { return number("--display-max-nits", v, 1e-3, 1e6, &o.settings.tone.display_max_nits); }},
      {"--chart-colors", nullptr, "paint each chart one flat colour instead of its light, in the same layout: shows the charts and lets a viewer's seams be counted (tests/browser)",
       [](CliOptions& o, const std::string&) { o.settings.chart_colors = true; return Status(); }},
      {"--false-color", "Q", "colour contours instead of tone mapping: luminance (nits) or illuminance (lux)",
       [](CliOptions& o, const std::string& v) {
         if (v == "luminance") o.settings.false_color = FalseColorQuantity::Luminance;
         else if (v == "illuminance") o.settings.false_color = FalseColorQuantity::Illuminance;
         else return Status::error("--false-color takes luminance or illuminance, not '" + v + "'");
         return Status(); }},
      {"--false-color-table", "FILE", "bands for --false-color, one 'LOWER_BOUND R G B' a line (default: ten logarithmic bands)",
       [](CliOptions& o, const std::string& v) { o.false_color_table_path = v; return Status(); }},
      {"--formats", "LIST", "what to write besides atlases and report: vrml, gltf or vrml,gltf (default)",
       [](CliOptions& o, const std::string& v) {
         o.write_vrml = o.write_gltf = false;
         std::stringstream ss(v);
         std::string f;
         while (std::getline(ss, f, ',')) {
           if (f == "vrml") o.write_vrml = true;
           else if (f == "gltf") o.write_gltf = true;
           else return Status::error("--formats takes vrml, gltf or vrml,gltf, not '" + v + "'");
         }
         if (!o.write_vrml && !o.write_gltf) return Status::error("--formats names no format");
         return Status(); }},
      {"--gzip", nullptr, "VRML: write <stem>.wrz (gzip-compressed) instead of <stem>.wrl",
       [](CliOptions& o, const std::string&) { o.gzip = true; return Status(); }},
      {"--gltf-separate", nullptr, "glTF: write <stem>.gltf + <stem>.bin referencing the atlas files, instead of one .glb",
       [](CliOptions& o, const std::string&) { o.gltf_separate = true; return Status(); }},
      {"--no-draco", nullptr, "glTF: plain accessors instead of KHR_draco_mesh_compression",
       [](CliOptions& o, const std::string&) { o.draco = false; return Status(); }},
      {"--draco-speed", "N", "glTF: Draco's speed setting, 0 (smallest) .. 10 (fastest) (default 5)",
       [](CliOptions& o, const std::string& v) { return integer("--draco-speed", v, 0, 10, &o.draco_speed); }},
      {"--draco-bits", "P,T", "glTF: Draco quantisation bits for positions and texture coordinates (default: from the tolerances)",
       [](CliOptions& o, const std::string& v) {
         auto comma = v.find(',');
         if (comma == std::string::npos) return Status::error("--draco-bits takes P,T (e.g. 14,12), not '" + v + "'");
         LUMITEX_RETURN_IF_ERROR(integer("--draco-bits", v.substr(0, comma), 1, 30, &o.draco_position_bits));
         return integer("--draco-bits", v.substr(comma + 1), 1, 30, &o.draco_uv_bits);
       }},
      {"--image-format", "F", "atlas images: png (default), jpeg or webp (webp: glTF only, with EXT_texture_webp)",
       [](CliOptions& o, const std::string& v) {
         if (v != "png" && v != "jpeg" && v != "webp") return Status::error("--image-format takes png, jpeg or webp, not '" + v + "'");
         o.image_format = v; return Status(); }},
      {"--image-quality", "Q", "jpeg/webp quality 1..100 (default 90)",
       [](CliOptions& o, const std::string& v) { return integer("--image-quality", v, 1, 100, &o.image_quality); }},
      {"--png-level", "N", "compression level of the atlas PNGs, 0..12 (default 7; see docs/BENCHMARKS.md)",
       [](CliOptions& o, const std::string& v) { o.png_level_given = true; return integer("--png-level", v, 0, 12, &o.png_level); }},
      {"--baseline", "KIND", "also write the paper's Figure 1 approach to compare with: vertex-color (<stem>.vertexcolor.glb)",
       [](CliOptions& o, const std::string& v) {
         if (v != "vertex-color") return Status::error("--baseline takes vertex-color, not '" + v + "'");
         o.baseline = true; return Status(); }},
      {"--lightmap-scene", nullptr, "also write <stem>.lightmap.glb: the input on these atlases (atlas uv in TEXCOORD_1, illuminance per corner), for baking them in another tool",
       [](CliOptions& o, const std::string&) { o.lightmap_scene = true; return Status(); }},
      {"--simplify-tolerance", "METRES", "geometric error curved charts' output meshes may have (default: half a texel of each chart, at most the scene's extent / 1000); planar regions are simplified exactly",
       [](CliOptions& o, const std::string& v) { return number("--simplify-tolerance", v, 1e-12, 1e9, &o.settings.simplify.tolerance_m); }},
      {"--no-simplify", nullptr, "write every triangle of the illumination map (no stage 8)",
       [](CliOptions& o, const std::string&) { o.settings.simplify.enabled = false; return Status(); }},
      {"--chart-cone", "DEG", "a generated chart keeps its normals within this angle of its first triangle's, 1..89 (default 30)",
       [](CliOptions& o, const std::string& v) { return number("--chart-cone", v, 1, 89, &o.settings.charts.cone_degrees); }},
      {"--ignore-texcoord-1", nullptr, "build charts from the geometry even where TEXCOORD_1 exists",
       [](CliOptions& o, const std::string&) { o.settings.charts.use_uv1 = false; return Status(); }},
      {"--threads", "N", "worker threads, 1..256 (default: all cores); the output is the same for any N",
       [](CliOptions& o, const std::string& v) { return integer("--threads", v, 1, 256, &o.settings.threads); }},
      {"--allow-outside-uris", nullptr, "read external buffers and images outside the input's folder (absolute paths, '..'); URLs are never read",
       [](CliOptions& o, const std::string&) { o.allow_outside_uris = true; return Status(); }},
      {"--max-memory", "GIB", "refuse inputs whose declared sizes need more memory than this, before reading them (default 8)",
       [](CliOptions& o, const std::string& v) { return number("--max-memory", v, 0.001, 1e6, &o.max_memory_gib); }},
      {"--quiet", nullptr, "no progress on stderr (errors and warnings still print)",
       [](CliOptions& o, const std::string&) { o.quiet = true; return Status(); }},
      {"--help", nullptr, "this text", [](CliOptions& o, const std::string&) { o.help = true; return Status(); }},
      {"--version", nullptr, "print the version", [](CliOptions& o, const std::string&) { o.version = true; return Status(); }},
  };
  return table;
}

}  // namespace

std::string help_text() {
  std::ostringstream o;
  o << "lumitex: bakes an illumination map into luminance texture atlases\n\n"
       "usage: lumitex export IN.gltf|IN.glb -o OUTDIR [options]\n\n"
       "Reads a glTF 2.0 scene whose vertices carry _ILLUMINANCE_FRONT (and optionally\n"
       "_ILLUMINANCE_BACK) in lux, and writes into OUTDIR:\n"
       "  <stem>_atlas_NN.png    the luminance atlases, shared by both scene files\n"
       "  <stem>.wrl             VRML97 (.wrz with --gzip)\n"
       "  <stem>.glb             glTF 2.0, unlit, Draco-compressed (.gltf + .bin with --gltf-separate)\n"
       "  <stem>.report.json     what was done and measured\n"
       "  <stem>_legend.png      with --false-color; <stem>.vertexcolor.glb with --baseline;\n"
       "  <stem>.lightmap.glb    with --lightmap-scene\n\n"
       "       lumitex tonemap IMAGE.exr --like OUTDIR/<stem>.report.json -o IMAGE.png [--scale NITS]\n\n"
       "Maps a linear image (a path-traced reference) to 8-bit sRGB with exactly the tone\n"
       "mapping (or false colour) that export used; --scale gives nits per image unit\n"
       "(default 1; 683 for a Cycles render in Blender's watt units).\n\n"
       "       lumitex measure IN.gltf OUTDIR [--samples N] [--lights lights.json] [--json FILE] [--surface-tolerance METRES]\n\n"
       "Measures what each output in OUTDIR shows (the .glb after Draco decoding, the VRML\n"
       "file as parsed, the vertex-colour baseline) against the exact display value at N\n"
       "area-weighted points (default 200000): mean, 99th percentile and maximum error in\n"
       "8-bit levels and CIEDE2000, overall and in the bright spot; --lights also measures\n"
       "against analytic lights (the examples' lights.json).\n\noptions of export:\n";
  for (const Option& op : options()) {
    std::string head = std::string("  ") + op.name + (op.arg ? std::string(" ") + op.arg : "");
    o << head;
    if (head.size() < 28) o << std::string(28 - head.size(), ' ');
    else o << "\n" << std::string(28, ' ');
    o << op.help << "\n";
  }
  o << "\nexit codes:\n"
       "  0  success\n"
       "  1  the input cannot be used (unreadable, malformed, or not a lit scene); nothing written\n"
       "  2  bad command line\n"
       "  3  the outputs cannot be written; the output folder is left as it was\n"
       "  130, 143  interrupted (SIGINT, SIGTERM); the output folder is left as it was\n";
  return o.str();
}

namespace {

// The small commands (tonemap, measure): their own short option tables.
struct SubOption {
  std::vector<std::string> names;
  bool takes_value;
  std::function<Status(CliOptions&, const std::string&)> apply;
};

Status parse_subcommand(int argc, const char* const* argv, const std::string& command, const std::vector<SubOption>& table,
                        CliOptions& o, std::vector<std::string>* positional) {
  o.command = command;
  std::string known;
  for (const SubOption& op : table) known += (known.empty() ? "" : ", ") + op.names[0];
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") { o.help = true; return Status(); }
    const SubOption* found = nullptr;
    for (const SubOption& op : table)
      for (const std::string& n : op.names)
        if (a == n) found = &op;
    if (found) {
      std::string value;
      if (found->takes_value) {
        if (i + 1 >= argc) return Status::error(a + " needs a value");
        value = argv[++i];
      }
      LUMITEX_RETURN_IF_ERROR(found->apply(o, value));
    } else if (a.size() > 1 && a[0] == '-') {
      return Status::error("unknown option " + a + " for " + command + " (it takes " + known + ")");
    } else {
      positional->push_back(a);
    }
  }
  return Status();
}

Status set_quiet(CliOptions& o, const std::string&) { o.quiet = true; return Status(); }

StatusOr<CliOptions> parse_tonemap_command(int argc, const char* const* argv) {
  static const std::vector<SubOption> table = {
      {{"--like"}, true, [](CliOptions& o, const std::string& v) { o.like_report = v; return Status(); }},
      {{"-o", "--output"}, true, [](CliOptions& o, const std::string& v) { o.output = v; return Status(); }},
      {{"--scale"}, true, [](CliOptions& o, const std::string& v) { return number("--scale", v, 1e-30, 1e30, &o.tonemap_scale); }},
      {{"--quiet", "-q"}, false, set_quiet},
  };
  CliOptions o;
  std::vector<std::string> positional;
  LUMITEX_RETURN_IF_ERROR(parse_subcommand(argc, argv, "tonemap", table, o, &positional));
  if (o.help) return o;
  if (positional.size() != 1) return Status::error("tonemap takes exactly one input image");
  o.input = positional[0];
  if (o.like_report.empty()) return Status::error("tonemap needs --like OUTDIR/<stem>.report.json");
  if (o.output.empty()) return Status::error("tonemap needs an output image: -o IMAGE.png");
  return o;
}

StatusOr<CliOptions> parse_measure_command(int argc, const char* const* argv) {
  static const std::vector<SubOption> table = {
      {{"--samples"}, true, [](CliOptions& o, const std::string& v) { return number("--samples", v, 1, 1e9, &o.measure_samples); }},
      {{"--lights"}, true, [](CliOptions& o, const std::string& v) { o.lights_json = v; return Status(); }},
      {{"--json"}, true, [](CliOptions& o, const std::string& v) { o.json_out = v; return Status(); }},
      {{"--surface-tolerance"}, true, [](CliOptions& o, const std::string& v) { return number("--surface-tolerance", v, 1e-12, 1e9, &o.measure_surface_tolerance); }},
      {{"--allow-outside-uris"}, false, [](CliOptions& o, const std::string&) { o.allow_outside_uris = true; return Status(); }},
      {{"--quiet", "-q"}, false, set_quiet},
  };
  CliOptions o;
  std::vector<std::string> positional;
  LUMITEX_RETURN_IF_ERROR(parse_subcommand(argc, argv, "measure", table, o, &positional));
  if (o.help) return o;
  if (positional.size() != 2) return Status::error("measure takes the export's input and its output folder: lumitex measure IN.gltf OUTDIR");
  o.input = positional[0];
  o.output = positional[1];
  return o;
}

}  // namespace

StatusOr<CliOptions> parse_command_line(int argc, const char* const* argv) {
  if (argc >= 2 && std::string(argv[1]) == "tonemap") return parse_tonemap_command(argc, argv);
  if (argc >= 2 && std::string(argv[1]) == "measure") return parse_measure_command(argc, argv);
  CliOptions o;
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a.size() > 1 && a[0] == '-') {
      std::string value;
      std::string name = a;
      auto eq = a.find('=');
      bool inline_value = a.rfind("--", 0) == 0 && eq != std::string::npos;
      if (inline_value) { name = a.substr(0, eq); value = a.substr(eq + 1); }
      const Option* found = nullptr;
      for (const Option& op : options())
        if (name == op.name) found = &op;
      if (!found) return Status::error("unknown option " + name + " (see lumitex --help)");
      if (found->arg && !inline_value) {
        if (i + 1 >= argc) return Status::error(name + " needs a value (" + found->arg + ")");
        value = argv[++i];
      } else if (!found->arg && inline_value) {
        return Status::error(name + " takes no value");
      }
      LUMITEX_RETURN_IF_ERROR(found->apply(o, value));
    } else {
      positional.push_back(a);
    }
  }
  if (o.help || o.version) return o;
  if (positional.empty()) return Status::error("no command (try: lumitex export IN.gltf -o OUTDIR)");
  o.command = positional[0];
  if (o.command != "export") return Status::error("unknown command '" + o.command + "' (the commands are: export, tonemap, measure)");
  if (positional.size() != 2) return Status::error("export takes exactly one input file");
  o.input = positional[1];
  if (o.output.empty()) return Status::error("export needs an output folder: -o DIR");
  // Options that contradict each other.
  const ToneMapSettings& t = o.settings.tone;
  bool fc = o.settings.false_color != FalseColorQuantity::None;
  if (!o.false_color_table_path.empty() && !fc) return Status::error("--false-color-table needs --false-color luminance|illuminance");
  if (fc && (t.key > 0 || t.white_nits > 0 || t.exposure > 0 || t.display_max_nits != 100.0 || t.op != ToneOperator::Reinhard))
    return Status::error("--false-color replaces tone mapping; it takes no --tonemap, --key, --white, --exposure or --display-max-nits");
  if (t.white_nits > 0 && t.op != ToneOperator::Reinhard) return Status::error("--white applies to --tonemap reinhard only");
  if (t.exposure > 0 && t.op != ToneOperator::Linear && t.op != ToneOperator::Aces)
    return Status::error("--exposure applies to --tonemap linear or aces only");
  if (t.exposure > 0 && t.key > 0) return Status::error("--exposure and --key both set the exposure; give one");
  if (t.key > 0 && t.op == ToneOperator::Ward) return Status::error("--key does not apply to --tonemap ward (it is photometric)");
  if (t.display_max_nits != 100.0 && t.op != ToneOperator::Ward) return Status::error("--display-max-nits applies to --tonemap ward only");
  if (o.gzip && !o.write_vrml) return Status::error("--gzip applies to VRML output, which --formats leaves out");
  if ((o.gltf_separate || !o.draco || o.draco_speed != 5) && !o.write_gltf)
    return Status::error("--gltf-separate, --no-draco and --draco-speed apply to glTF output, which --formats leaves out");
  if (!o.draco && o.draco_speed != 5) return Status::error("--draco-speed contradicts --no-draco");
  if (!o.draco && o.draco_position_bits > 0) return Status::error("--draco-bits contradicts --no-draco");
  if (o.image_format == "webp" && o.write_vrml)
    return Status::error("--image-format webp: VRML97 browsers read PNG and JPEG only; use --formats gltf for WebP");
  if (o.image_quality > 0 && o.image_format == "png") return Status::error("--image-quality applies to --image-format jpeg or webp (PNG is lossless)");
  if (o.png_level_given && o.image_format != "png") return Status::error("--png-level applies to --image-format png only");
  if (o.settings.chart_colors && fc) return Status::error("--chart-colors and --false-color both choose the atlases' colours; give one");
  if (o.baseline && fc) return Status::error("--baseline vertex-color compares tone mapping; it takes no --false-color");
  if (o.settings.density.min_texels_per_metre > o.settings.density.max_texels_per_metre)
    return Status::error("--texels-per-metre is above --max-texels-per-metre");
  if (o.settings.pack.atlas_size <= max_rect_overhead(o.settings.pack) + 1)
    return Status::error("--gutter and --mip-levels leave no room in --atlas-size");
  return o;
}

}  // namespace lumitex
