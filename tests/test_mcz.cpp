// The compact .mcz format: lossless on the quantized codes, within half a step of the input, watertight
// where the zipper made it so, and every malformed file refused with one line.
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include "mcgim_file.h"
#include "mcz.h"
#include "mcz_bits.h"
#include "reconstruct.h"
#include "synthetic.h"

namespace mcgim {
namespace {

std::string asset(const char* name) { return std::string(MCGIM_ASSETS_DIR) + "/" + name; }
std::string output(const std::string& name) {
  std::filesystem::create_directories(MCGIM_TEST_OUTPUT_DIR);
  return std::string(MCGIM_TEST_OUTPUT_DIR) + "/mcz_" + name;
}

// Spot's MCGIM at 8K samples, 25 charts (zippered, optimized; built by `mcgim build assets/spot.obj --budget
// 8192` and frozen in tests/data, so that builder changes do not retarget these tests), and its source mesh.
struct Built {
  Mesh mesh;
  GeometryImage image;
};
const Built& spot() {
  static const Built built = [] {
    Built b;
    auto mesh = loadMesh(asset("spot.obj"));
    EXPECT_TRUE(mesh.ok());
    b.mesh = std::move(*mesh);
    auto image = readMcgim(std::string(MCGIM_TEST_DATA_DIR) + "/spot_8k.exr");
    EXPECT_TRUE(image.ok()) << (image ? "" : image.error().message);
    b.image = std::move(*image);
    return b;
  }();
  return built;
}

std::vector<GeometryImage> inputs() {
  GeometryImage with_text = syntheticHeightField(20);
  with_text.source = "height field.obj";
  with_text.attributes["options"] = "a=1 b=2";
  return {syntheticSphere(12), syntheticTorus(16, 12, 3), with_text, spot().image};
}

void expectSameGrid(const GeometryImage& a, const GeometryImage& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  EXPECT_EQ(a.chart_count, b.chart_count);
  EXPECT_EQ(a.chart, b.chart);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.attributes, b.attributes);
  for (size_t i = 0; i < a.size(); ++i) {
    if (!a.defined(i)) continue;
    for (size_t k = 0; k < 3; ++k) ASSERT_EQ(std::memcmp(&a.position[i][k], &b.position[i][k], 4), 0) << i;
  }
}

std::string encoded(const GeometryImage& image, int bits = 12, McgimPredictor p = McgimPredictor::Hierarchical,
                    bool seams = false) {
  EncodeOptions options;
  options.bits = bits;
  options.predictor = p;
  options.seam_prediction = seams;
  auto bytes = encodeMcz({image}, options);
  EXPECT_TRUE(bytes.ok()) << (bytes ? "" : bytes.error().message);
  return bytes ? *bytes : std::string();
}

void expectRefused(const std::string& bytes, const std::string& why) {
  auto r = decodeMcz(bytes, "bad.mcz");
  ASSERT_FALSE(r.ok()) << why;
  EXPECT_EQ(r.error().code, ErrorCode::BadInput);
  EXPECT_EQ(r.error().message.rfind("bad.mcz: ", 0), 0u) << r.error().message;
  EXPECT_EQ(r.error().message.find('\n'), std::string::npos);
}

void putU32At(std::string& bytes, size_t at, uint32_t v) {
  for (int k = 0; k < 4; ++k) bytes[at + size_t(k)] = char(uint8_t(v >> (8 * k)));
}

}  // namespace

TEST(Mcz, RoundTripEqualsTheQuantizedImageBitForBit) {
  for (const GeometryImage& image : inputs())
    for (int bits : {4, 8, 12, 16, 24})
      for (McgimPredictor p : {McgimPredictor::Parallelogram, McgimPredictor::Hierarchical})
        for (bool seams : {false, true}) {
          SCOPED_TRACE("bits " + std::to_string(bits) + " predictor " + std::to_string(int(p)) + " seams " +
                       std::to_string(seams));
          auto levels = decodeMcz(encoded(image, bits, p, seams), "x.mcz");
          ASSERT_TRUE(levels.ok()) << levels.error().message;
          ASSERT_EQ(levels->size(), 1u);
          const GeometryImage expected = quantizePositions(image, quantizationFor(image, bits));
          expectSameGrid(expected, levels->front());
          ASSERT_TRUE(levels->front().quantization.has_value());
          EXPECT_EQ(levels->front().quantization->bits, bits);
        }
}

TEST(Mcz, EveryCoordinateIsWithinHalfAStepOfTheInput) {
  for (const GeometryImage& image : inputs())
    for (int bits : {6, 10, 14, 20}) {
      const PositionQuantization q = quantizationFor(image, bits);
      const GeometryImage out = decodeMcz(encoded(image, bits), "x.mcz")->front();
      for (size_t i = 0; i < image.size(); ++i)
        if (image.defined(i))
          for (size_t k = 0; k < 3; ++k) {
            const float p = image.position[i][k], d = out.position[i][k];
            // Half a step, and the rounding of the dequantization's float multiply and add.
            const float rounding =
                2 * std::numeric_limits<float>::epsilon() * std::max(std::abs(p), std::abs(q.origin[k]));
            ASSERT_LE(std::abs(double(p) - double(d)), 0.5 * double(q.step) + double(rounding))
                << i << " bits " << bits;
          }
    }
}

TEST(Mcz, ZipperedSeamsDecodeToOnePositionAndStayWatertight) {
  const Built& b = spot();
  const MeshStats reference = measureMesh(b.mesh);
  ASSERT_TRUE(measureWatertightness(b.image, reference).watertight);
  for (int bits : {10, 12, 16}) {
    const GeometryImage out =
        decodeMcz(encoded(b.image, bits, McgimPredictor::Hierarchical, bits == 12), "x.mcz")->front();
    Watertightness w = measureWatertightness(out, reference);
    EXPECT_TRUE(w.watertight) << "bits " << bits << ": " << w.reason;
    // Samples that shared a position before share one after, whatever their charts.
    std::map<Float3, Float3> decoded_of;
    size_t shared = 0;
    for (size_t i = 0; i < b.image.size(); ++i) {
      if (!b.image.defined(i)) continue;
      auto [it, fresh] = decoded_of.emplace(b.image.position[i], out.position[i]);
      if (!fresh) {
        ++shared;
        EXPECT_EQ(it->second, out.position[i]) << "sample " << i;
      }
    }
    EXPECT_GT(shared, 100u);
  }
}

TEST(Mcz, ReencodingADecodedFileReproducesItsBytes) {
  const std::string first = encoded(spot().image, 11);
  const GeometryImage decoded = decodeMcz(first, "x.mcz")->front();
  EXPECT_EQ(encoded(decoded, 11), first);
  // Through an OpenEXR file, which records the grid of codes.
  const std::string exr = output("decoded.exr");
  ASSERT_TRUE(writeMcgim(decoded, exr).ok());
  auto back = readMcgim(exr);
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_TRUE(back->quantization.has_value());
  EXPECT_EQ(encoded(*back, 11), first);
}

// An OpenEXR MCGIM whose header names a quantization grid its positions leave is refused; the writer records
// the grid only while the positions lie on it.
TEST(Mcz, AnExrWhosePositionsLeaveItsQuantizationGridIsRefused) {
  GeometryImage image = quantizePositions(syntheticSphere(8), quantizationFor(syntheticSphere(8), 8));
  size_t moved = 0;
  while (!image.defined(moved)) ++moved;
  const float off = image.position[moved][1] + image.quantization->step * 0.25f;
  const std::string exr = output("off_grid.exr");
  ASSERT_TRUE(writeMcgim(image, exr).ok());
  {  // Move one sample off the grid in the file, the header (and its mcgim.quantization) kept.
    Imf::InputFile in(exr.c_str());
    const Imf::Header header = in.header();
    const int w = image.width, h = image.height;
    std::vector<float> x(size_t(w) * size_t(h)), y(x.size()), z(x.size());
    std::vector<uint32_t> chart(x.size());
    Imf::FrameBuffer fb;
    fb.insert("X", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(x.data()), 4, 4 * size_t(w)));
    fb.insert("Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(y.data()), 4, 4 * size_t(w)));
    fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(z.data()), 4, 4 * size_t(w)));
    fb.insert("chart", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(chart.data()), 4, 4 * size_t(w)));
    in.setFrameBuffer(fb);
    in.readPixels(0, h - 1);
    y[moved] = off;
    Imf::OutputFile out(exr.c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(h);
  }
  auto r = readMcgim(exr);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("off the grid"), std::string::npos) << r.error().message;
  // Written from the moved image itself, the file carries no grid and reads back.
  image.position[moved][1] = off;
  ASSERT_TRUE(writeMcgim(image, exr).ok());
  auto moved_back = readMcgim(exr);
  ASSERT_TRUE(moved_back.ok()) << moved_back.error().message;
  EXPECT_FALSE(moved_back->quantization.has_value());
}

TEST(Mcz, SeveralLevelsRoundTripInOrder) {
  const std::vector<GeometryImage> levels = {syntheticTorus(32, 16, 2), syntheticTorus(16, 8, 2), syntheticSphere(6)};
  EncodeOptions options;
  options.bits = 14;
  auto bytes = encodeMcz(levels, options);
  ASSERT_TRUE(bytes.ok());
  auto back = decodeMcz(*bytes, "x.mcz");
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_EQ(back->size(), levels.size());
  for (size_t l = 0; l < levels.size(); ++l)
    expectSameGrid(quantizePositions(levels[l], quantizationFor(levels[l], 14)), (*back)[l]);
}

TEST(Mcz, ReadMcgimReadsAMczFileByItsMagicAndWritesAtomically) {
  const std::string path = output("spot.mcz");
  EncodeOptions options;
  ASSERT_TRUE(writeMcz({spot().image}, path, options).ok());
  auto image = readMcgim(path);
  ASSERT_TRUE(image.ok()) << image.error().message;
  expectSameGrid(quantizePositions(spot().image, quantizationFor(spot().image, options.bits)), *image);
  EXPECT_TRUE(isMcgimPath("a/B.MCZ"));
  EXPECT_TRUE(isMczPath("x.mcz"));
  EXPECT_FALSE(isMczPath("x.exr"));
  // A failed write leaves nothing: an image the format refuses.
  GeometryImage bad = syntheticSphere(4);
  bad.chart[0] = bad.chart_count + 3;
  const std::string refused = output("refused.mcz");
  std::filesystem::remove(refused);
  EXPECT_FALSE(writeMcz({bad}, refused, options).ok());
  for (const auto& e : std::filesystem::directory_iterator(MCGIM_TEST_OUTPUT_DIR))
    EXPECT_EQ(e.path().filename().string().rfind("mcz_refused", 0), std::string::npos) << e.path();
}

// A .mcz's header gives level 0's attributes without its streams: a file whose payload is damaged (the checksum
// fails) still names them; a damaged header does not.
TEST(Mcz, AttributesReadFromTheHeaderAloneNeedNoStream) {
  GeometryImage image = syntheticHeightField(20);
  image.attributes["options"] = "a=1 b=2";
  image.attributes["source_hash"] = "fnv1a64:0123456789abcdef";
  GeometryImage coarse = syntheticHeightField(10);
  coarse.attributes = image.attributes;
  const std::string path = output("attributes.mcz");
  ASSERT_TRUE(writeMcz({image, coarse}, path).ok());
  auto header = readMcgimAttributes(path);
  ASSERT_TRUE(header.ok()) << header.error().message;
  EXPECT_EQ(*header, image.attributes);
  std::string bytes = encoded(image);
  bytes[bytes.size() - 5] = char(bytes[bytes.size() - 5] ^ 0x5a);  // the last stream's last byte
  const std::string damaged = output("attributes_damaged.mcz");
  { std::ofstream(damaged, std::ios::binary) << bytes; }
  EXPECT_FALSE(readMcgimLevels(damaged).ok());
  auto still = readMczAttributes(damaged);
  ASSERT_TRUE(still.ok()) << still.error().message;
  EXPECT_EQ(*still, image.attributes);
  {
    std::ofstream(damaged, std::ios::binary) << bytes.substr(0, 20);  // cut inside the header
  }
  auto cut = readMcgimAttributes(damaged);
  ASSERT_FALSE(cut.ok());
  EXPECT_EQ(cut.error().code, ErrorCode::BadInput);
  EXPECT_NE(cut.error().message.find(damaged), std::string::npos) << cut.error().message;
}

TEST(Mcz, TruncatedFilesAreRefused) {
  const std::string bytes = encoded(syntheticTorus(16, 12, 3));
  for (size_t n = 0; n < bytes.size(); n += std::max<size_t>(1, bytes.size() / 97))
    expectRefused(bytes.substr(0, n), "prefix");
  expectRefused(bytes.substr(0, bytes.size() - 1), "last byte");
}

TEST(Mcz, AnyFlippedByteFailsTheChecksum) {
  const std::string bytes = encoded(syntheticSphere(10));
  for (size_t at = 16; at < bytes.size(); at += 7) {
    std::string bad = bytes;
    bad[at] = char(bad[at] ^ 0x10);
    auto r = decodeMcz(bad, "bad.mcz");
    ASSERT_FALSE(r.ok()) << "byte " << at;
    EXPECT_NE(r.error().message.find("checksum"), std::string::npos) << r.error().message;
  }
}

TEST(Mcz, WrongMagicVersionOrHeaderSizeIsRefusedBeforeTheChecksum) {
  const std::string bytes = encoded(syntheticSphere(6));
  std::string magic = bytes;
  magic[1] = 'X';
  expectRefused(magic, "magic");
  std::string version = bytes;
  putU32At(version, 8, 2);
  expectRefused(version, "version");
  EXPECT_NE(decodeMcz(version, "bad.mcz").error().message.find("version 2"), std::string::npos);
  std::string huge = bytes;
  putU32At(huge, 12, 0xFFFFFFF0u);
  expectRefused(huge, "header size");
  EXPECT_NE(decodeMcz(huge, "bad.mcz").error().message.find("exceeds"), std::string::npos);
  std::string past = bytes;
  putU32At(past, 12, uint32_t(bytes.size()));
  expectRefused(past, "header past the end");
}

// A file with a valid checksum whose content lies: sizes, counts and codes out of range are found anyway.
TEST(Mcz, InconsistentContentUnderAValidChecksumIsRefused) {
  const std::string bytes = encoded(syntheticTorus(12, 10, 2), 10);
  auto resealed = [](std::string b) {
    const size_t body = b.size() - 4;
    uLong crc = crc32_z(0L, reinterpret_cast<const Bytef*>(b.data()), body);
    putU32At(b, body, uint32_t(crc));
    return b;
  };
  // Header layout from offset 16: level count, width, height, chart count, bits, predictor, 2 zeros, ...
  for (auto [at, value] : std::vector<std::pair<size_t, uint32_t>>{
           {16, 0}, {16, 99}, {20, 0}, {20, 1u << 20}, {24, 5}, {28, 0}, {28, 0x7FFFFFFF}})
    expectRefused(resealed([&] {
                    std::string b = bytes;
                    putU32At(b, at, value);
                    return b;
                  }()),
                  "field at " + std::to_string(at));
  for (uint8_t bits : {uint8_t(0), uint8_t(25)}) {
    std::string b = bytes;
    b[32] = char(bits);
    expectRefused(resealed(b), "bits");
  }
  std::string predictor = bytes;
  predictor[33] = 7;
  expectRefused(resealed(predictor), "predictor");
  // The first residual byte of the last stream changed: a different (valid) stream, or a code out of range.
  std::string tail = bytes;
  tail[tail.size() - 12] = char(tail[tail.size() - 12] ^ 0xFF);
  auto r = decodeMcz(resealed(tail), "bad.mcz");
  if (!r.ok()) {
    EXPECT_EQ(r.error().message.find('\n'), std::string::npos);
  }
}

TEST(Mcz, EncodingRefusesBadOptionsAndImages) {
  EncodeOptions options;
  options.bits = 0;
  EXPECT_EQ(encodeMcz({syntheticSphere(4)}, options).error().code, ErrorCode::BadUsage);
  options.bits = 25;
  EXPECT_EQ(encodeMcz({syntheticSphere(4)}, options).error().code, ErrorCode::BadUsage);
  EXPECT_EQ(encodeMcz({}, EncodeOptions{}).error().code, ErrorCode::BadUsage);
  GeometryImage nan = syntheticSphere(4);
  for (size_t i = 0; i < nan.size(); ++i)
    if (nan.defined(i)) {
      nan.position[i][0] = std::numeric_limits<float>::quiet_NaN();
      break;
    }
  EXPECT_EQ(encodeMcz({nan}, EncodeOptions{}).error().code, ErrorCode::BadInput);
}

// The coarse-to-fine cubic prediction and the residual groups code a built MCGIM in fewer bytes than the
// row-by-row parallelogram rule, seam prediction in fewer still, and all far fewer than the OpenEXR file.
TEST(Mcz, HierarchicalPredictionCodesABuiltMcgimSmallerThanParallelogram) {
  const GeometryImage& image = spot().image;
  const size_t hierarchical = encoded(image, 12, McgimPredictor::Hierarchical).size();
  const size_t parallelogram = encoded(image, 12, McgimPredictor::Parallelogram).size();
  EXPECT_LT(hierarchical, parallelogram);
  EXPECT_LT(encoded(image, 12, McgimPredictor::Hierarchical, true).size(), hierarchical);
  const std::string exr = output("spot8k.exr");
  ASSERT_TRUE(writeMcgim(image, exr).ok());
  EXPECT_LT(hierarchical * 5, std::filesystem::file_size(exr));
}

// Distinct samples closer than a step share a code and weld: the topology check sees it.
TEST(ChooseBits, BitsCoarseEnoughToWeldDistinctSamplesChangeTheTopology) {
  const GeometryImage& image = spot().image;
  EXPECT_FALSE(topologyChange(image, quantizePositions(image, quantizationFor(image, 4))).empty());
  EXPECT_EQ(topologyChange(image, quantizePositions(image, quantizationFor(image, 16))), "");
  EXPECT_EQ(topologyChange(image, image), "");
}

TEST(ChooseBits, PicksTheFewestBitsWithinTheAllowedLoss) {
  const Built& b = spot();
  BitsOptions options;
  options.samples = 200000;
  BitsReport r = chooseBits(b.mesh, b.image, options);
  ASSERT_GT(r.bits, options.min_bits);
  ASSERT_LT(r.bits, options.max_bits);
  auto psnr = [&](int bits) {
    for (const BitsTry& t : r.tried)
      if (t.bits == bits) return t.geometry_psnr;
    ADD_FAILURE() << "bits " << bits << " not measured";
    return 0.0;
  };
  EXPECT_GE(psnr(r.bits), r.unquantized_psnr - options.max_loss_db);
  for (const BitsTry& t : r.tried) {
    EXPECT_TRUE(t.bits != r.bits || t.topology_kept) << t.bits;
  }
  EXPECT_LT(psnr(r.bits - 1), r.unquantized_psnr - options.max_loss_db);
  for (size_t k = 1; k < r.tried.size(); ++k) EXPECT_LT(r.tried[k - 1].bits, r.tried[k].bits);
}

}  // namespace mcgim
