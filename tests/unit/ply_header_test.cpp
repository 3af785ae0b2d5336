// The one PLY header reader (proto/format/ply_header.*) shared by the mesh loader, the baseline's
// point-cloud reader and the hierarchy PLY reader.
#include "format/ply_header.h"

#include <gtest/gtest.h>

#include <string>

#include "errors/errors.h"

namespace stipple {
namespace {

std::string refusal(const std::string& header, const PlyHeaderParams& params = {}) {
  try {
    read_ply_header(header, "f.ply", params);
  } catch (const InvalidInput& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("f.ply: ", 0), 0u) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    return m;
  }
  ADD_FAILURE() << "expected InvalidInput for: " << header;
  return {};
}

TEST(PlyHeader, ReadsElementsPropertiesCommentsAndTheBodyOffset) {
  const std::string text =
      "ply\r\nformat binary_big_endian 1.0\r\ncomment made by a scanner\r\nobj_info x\r\n"
      "element vertex 3\r\nproperty float32 x\r\nproperty double y\r\n\r\n"
      "element face 1\r\nproperty list uchar uint vertex_index\r\nend_header\r\nBODY";
  const PlyHeader h = read_ply_header(text, "f.ply");
  EXPECT_EQ(h.encoding, PlyEncoding::BinaryBigEndian);
  EXPECT_EQ(h.version, "1.0");
  ASSERT_EQ(h.comments.size(), 1u);
  EXPECT_EQ(h.comments[0], "made by a scanner");
  ASSERT_EQ(h.elements.size(), 2u);
  EXPECT_EQ(h.elements[0].count, 3u);
  EXPECT_EQ(h.elements[0].properties[1].type, PlyType::Float64);
  const PlyElement* face = h.find("face");
  ASSERT_NE(face, nullptr);
  ASSERT_EQ(face->find("vertex_index"), 0);
  EXPECT_TRUE(face->properties[0].is_list);
  EXPECT_EQ(face->properties[0].count_type, PlyType::Uint8);
  EXPECT_EQ(face->properties[0].type, PlyType::Uint32);
  EXPECT_EQ(text.substr(h.body_offset), "BODY");
}

TEST(PlyHeader, RefusesMalformedHeaders) {
  const std::string start = "ply\nformat ascii 1.0\n";
  EXPECT_NE(refusal("PLY\nformat ascii 1.0\nend_header\n").find("magic"), std::string::npos);
  EXPECT_NE(refusal("ply\nend_header\n").find("no format"), std::string::npos);
  EXPECT_NE(refusal(start + "format ascii 1.0\nend_header\n").find("two format"),
            std::string::npos);
  EXPECT_NE(refusal("ply\nformat utf8 1.0\nend_header\n").find("unknown PLY format"),
            std::string::npos);
  EXPECT_NE(refusal(start + "property float x\nend_header\n").find("before any element"),
            std::string::npos);
  EXPECT_NE(refusal(start + "element vertex -1\nend_header\n").find("element count"),
            std::string::npos);
  EXPECT_NE(refusal(start + "element v 1\nproperty half x\nend_header\n").find("unknown"),
            std::string::npos);
  EXPECT_NE(refusal(start + "element v 1\nproperty list float int i\nend_header\n")
                .find("not an integer"),
            std::string::npos);
  EXPECT_NE(refusal(start + "element v 1\nproperty float x\nproperty int x\nend_header\n")
                .find("twice"),
            std::string::npos);
  EXPECT_NE(refusal(start + "element v 1\n").find("no end_header"), std::string::npos);
  EXPECT_NE(refusal(start + "bogus line\nend_header\n").find("unknown PLY header keyword"),
            std::string::npos);
  PlyHeaderParams strict;
  strict.allow_crlf = false;
  EXPECT_NE(refusal("ply\r\nformat ascii 1.0\r\nend_header\r\n", strict).find("CRLF"),
            std::string::npos);
  PlyHeaderParams small;
  small.max_header_bytes = 64;
  EXPECT_NE(refusal(start + "comment " + std::string(100, 'x') + "\nend_header\n", small)
                .find("longer than the limit"),
            std::string::npos);
}

}  // namespace
}  // namespace stipple
