// Writes fuzz_draco's seeds (tests/fuzz/seeds_draco/): small meshes encoded by
// Draco's own encoder with POSITION and a 3-float generic attribute (the
// illuminance), each behind the 4-byte header fuzz_common.h's draco_glb reads.
//   fuzz_make_draco_seeds OUT_DIR
#include <cstdio>
#include <fstream>
#include <string>

#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_draco_seeds OUT_DIR\n");
    return 2;
  }
  // n x n grids of quads; the header's counts are one byte each, so the 12 x 12
  // grid's 288 triangles disagree with its accessor: a case worth having too.
  for (int n : {1, 2, 8, 12}) {
    for (int method : {0, 1}) {           // sequential, edgebreaker
      const int faces = 2 * n * n;
      draco::TriangleSoupMeshBuilder b;
      b.Start(faces);
      int pos = b.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
      int ill = b.AddAttribute(draco::GeometryAttribute::GENERIC, 3, draco::DT_FLOAT32);
      int f = 0;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          float x0 = float(i) / n, x1 = float(i + 1) / n, y0 = float(j) / n, y1 = float(j + 1) / n;
          const float q[2][3][3] = {{{x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}}, {{x0, y0, 0}, {x1, y1, 0}, {x0, y1, 0}}};
          for (const auto& t : q) {
            float e[3][3];
            for (int k = 0; k < 3; ++k)
              for (int c = 0; c < 3; ++c) e[k][c] = 100.0f + 400.0f * t[k][0] + 50.0f * c;
            b.SetAttributeValuesForFace(pos, draco::FaceIndex(f), t[0], t[1], t[2]);
            b.SetAttributeValuesForFace(ill, draco::FaceIndex(f), e[0], e[1], e[2]);
            ++f;
          }
        }
      std::unique_ptr<draco::Mesh> mesh = b.Finalize();
      if (!mesh) return 1;
      draco::Encoder enc;
      enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, 14);
      enc.SetEncodingMethod(method == 0 ? draco::MESH_SEQUENTIAL_ENCODING : draco::MESH_EDGEBREAKER_ENCODING);
      draco::EncoderBuffer buf;
      if (!enc.EncodeMeshToBuffer(*mesh, &buf).ok()) return 1;
      const unsigned points = mesh->num_points(), tris = mesh->num_faces();
      unsigned char h[4] = {static_cast<unsigned char>((points - 1) & 0xff), static_cast<unsigned char>((tris - 1) & 0xff),
                            static_cast<unsigned char>(mesh->attribute(pos)->unique_id()),
                            static_cast<unsigned char>(mesh->attribute(ill)->unique_id())};
      std::string path = std::string(argv[1]) + "/grid" + std::to_string(n) + (method ? "_edgebreaker" : "_sequential") + ".bin";
      std::ofstream out(path, std::ios::binary);
      out.write(reinterpret_cast<const char*>(h), 4);
      out.write(buf.data(), std::streamsize(buf.size()));
      if (!out) return 1;
      std::printf("%s: %u points, %u triangles, %zu bytes\n", path.c_str(), points, tris, buf.size());
    }
  }
  return 0;
}
