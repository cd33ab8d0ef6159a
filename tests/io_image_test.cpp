// Image files: the sRGB transfer function against published values, format round trips, and the
// write-to-temporary-then-rename contract. Files are inspected with OpenImageIO directly where the
// question is what ended up on disk (bit depth, channel names), not what our reader makes of it.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "core/image_io.h"

namespace fs = std::filesystem;
using namespace sel;

namespace {

class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("selective-io-" + std::string(info->name()) + "-" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  fs::path operator/(const std::string& name) const { return path_ / name; }
  const fs::path& path() const { return path_; }

  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(path_)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }

 private:
  fs::path path_;
};

struct RawFile {
  OIIO::ImageSpec spec;
  std::vector<uint8_t> bytes;  // native UINT8 pixels
};

RawFile read_bytes(const fs::path& p) {
  auto in = OIIO::ImageInput::open(p.string());
  EXPECT_TRUE(in) << OIIO::geterror();
  RawFile f;
  if (!in) return f;
  f.spec = in->spec();
  f.bytes.resize(size_t(f.spec.width) * f.spec.height * f.spec.nchannels);
  EXPECT_TRUE(in->read_image(0, 0, 0, f.spec.nchannels, OIIO::TypeDesc::UINT8, f.bytes.data()));
  return f;
}

ImageRGB gradient(int w, int h) {
  ImageRGB img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.at(x, y) = vec3(float(x) / float(w - 1), float(y) / float(h - 1),
                          float((x * 7 + y * 13) % 101) / 100.f);
  return img;
}

}  // namespace

// Published values of IEC 61966-2-1 (and e.g. Wikipedia's "sRGB" article).
TEST(Srgb, EncodeMatchesPublishedValues) {
  EXPECT_NEAR(srgb_encode(0.5f), 0.735357f, 2e-6f);
  EXPECT_NEAR(srgb_encode(0.18f), 0.461356f, 2e-6f);
  EXPECT_FLOAT_EQ(srgb_encode(0.f), 0.f);
  EXPECT_NEAR(srgb_encode(1.f), 1.f, 1e-6f);
  // Below the knee the curve is linear with slope 12.92, not a power law.
  EXPECT_NEAR(srgb_encode(0.001f), 0.01292f, 1e-7f);
  // The knee: 0.0031308 maps to 0.04045 from both sides.
  EXPECT_NEAR(srgb_encode(0.0031308f), 0.04045f, 1e-6f);
  EXPECT_NEAR(srgb_encode(std::nextafter(0.0031308f, 1.f)), 0.04045f, 1e-5f);
}

TEST(Srgb, DecodeMatchesPublishedValues) {
  EXPECT_NEAR(srgb_decode(0.735357f), 0.5f, 2e-6f);
  EXPECT_NEAR(srgb_decode(0.461356f), 0.18f, 2e-6f);
  EXPECT_NEAR(srgb_decode(0.04045f), 0.0031308f, 1e-7f);
  EXPECT_NEAR(srgb_decode(128.f / 255.f), 0.2158605f, 2e-6f);  // the 8-bit code 128
  EXPECT_NEAR(srgb_decode(1.f), 1.f, 1e-6f);
  EXPECT_FLOAT_EQ(srgb_decode(0.f), 0.f);
}

TEST(Srgb, RoundTripAndMonotonic) {
  float prev = -1.f;
  for (int i = 0; i <= 10000; ++i) {
    const float x = float(i) / 10000.f;
    const float e = srgb_encode(x);
    EXPECT_GT(e, prev) << x;
    prev = e;
    EXPECT_NEAR(srgb_decode(e), x, 1e-6f + 1e-5f * x) << x;
  }
}

TEST(ImageIo, ExrRgbRoundTripIsBitExact) {
  TempDir dir;
  ImageRGB img = gradient(37, 23);  // odd sizes catch stride mistakes
  // Special values are the caller's business: they must survive unchanged.
  img.at(0, 0) = vec3(std::numeric_limits<float>::quiet_NaN(), INFINITY, -INFINITY);
  img.at(1, 0) = vec3(-1.5f, 1e30f, std::numeric_limits<float>::denorm_min());
  img.at(2, 0) = vec3(0.1f, 1.f / 3.f, 65504.5f);
  const fs::path p = dir / "rgb.exr";
  write_exr(p.string(), img);
  const ImageRGB back = read_rgb(p.string());
  ASSERT_EQ(back.width, img.width);
  ASSERT_EQ(back.height, img.height);
  EXPECT_EQ(0, std::memcmp(back.pixels.data(), img.pixels.data(), img.size() * sizeof(vec3)));

  const RawFile f = read_bytes(p);
  EXPECT_EQ(f.spec.format, OIIO::TypeDesc::FLOAT);
  ASSERT_EQ(f.spec.nchannels, 3);
  EXPECT_EQ(f.spec.channelnames[0], "R");
  EXPECT_EQ(f.spec.channelnames[2], "B");
}

TEST(ImageIo, ExrGreyIsOneFloatChannelNamedY) {
  TempDir dir;
  ImageF img(5, 3);
  for (size_t i = 0; i < img.size(); ++i) img.pixels[i] = 0.1f * float(i) - 0.3f;
  img.pixels[4] = std::numeric_limits<float>::quiet_NaN();
  const fs::path p = dir / "grey.exr";
  write_exr(p.string(), img);
  const ImageF back = read_grey(p.string());
  ASSERT_EQ(back.size(), img.size());
  EXPECT_EQ(0, std::memcmp(back.pixels.data(), img.pixels.data(), img.size() * sizeof(float)));
  const RawFile f = read_bytes(p);
  EXPECT_EQ(f.spec.format, OIIO::TypeDesc::FLOAT);
  ASSERT_EQ(f.spec.nchannels, 1);
  EXPECT_EQ(f.spec.channelnames[0], "Y");
}

TEST(ImageIo, PngRoundTripWithinHalfAStep) {
  TempDir dir;
  const ImageRGB img = gradient(64, 17);
  const fs::path p = dir / "rgb.png";
  write_png(p.string(), img);
  const ImageRGB back = read_rgb(p.string());
  ASSERT_EQ(back.width, img.width);
  ASSERT_EQ(back.height, img.height);
  const float half_step = 0.5f / 255.f + 1e-6f;
  for (size_t i = 0; i < img.size(); ++i)
    for (int c = 0; c < 3; ++c)
      ASSERT_NEAR(srgb_encode(back.pixels[i][c]), srgb_encode(img.pixels[i][c]), half_step)
          << "pixel " << i << " channel " << c;
}

TEST(ImageIo, PngIsEightBitSrgbRoundedToNearest) {
  TempDir dir;
  ImageRGB img(6, 1);
  img.at(0, 0) = vec3(0.5f, 0.18f, 0.f);  // 0.735357 * 255 = 187.52 -> 188 (gamma 2.2 gives 186)
  // Just below and above a half step in encoded space: 100.4 -> 100, 100.6 -> 101.
  img.at(1, 0) = vec3(srgb_decode(100.4f / 255.f), srgb_decode(100.6f / 255.f), 1.f);
  // Clamping: NaN -> 0, +inf and > 1 -> 255, negative -> 0.
  img.at(2, 0) = vec3(std::numeric_limits<float>::quiet_NaN(), INFINITY, -INFINITY);
  img.at(3, 0) = vec3(2.f, -0.5f, 1e-9f);
  const fs::path p = dir / "codes.png";
  write_png(p.string(), img);
  const RawFile f = read_bytes(p);
  EXPECT_EQ(f.spec.format, OIIO::TypeDesc::UINT8);
  ASSERT_EQ(f.spec.nchannels, 3);
  const std::vector<uint8_t> expected = {188, 118, 0, 100, 101, 255, 0, 255, 0, 255, 0, 0};
  EXPECT_EQ(std::vector<uint8_t>(f.bytes.begin(), f.bytes.begin() + 12), expected);
  // 0.18 -> 0.461356 * 255 = 117.65 -> 118 (checked above); the file says it is sRGB.
  EXPECT_EQ(f.spec.get_string_attribute("oiio:ColorSpace"), "sRGB");
}

TEST(ImageIo, GreyPngHasNoTransferFunction) {
  TempDir dir;
  ImageF counts(17, 1);
  for (int n = 0; n <= 16; ++n) counts.pixels[size_t(n)] = float(n);
  const fs::path p = dir / "spp.png";
  write_png(p.string(), counts, 1.f / 16.f);
  const RawFile f = read_bytes(p);
  ASSERT_EQ(f.spec.nchannels, 1);
  EXPECT_EQ(f.spec.format, OIIO::TypeDesc::UINT8);
  for (int n = 0; n <= 16; ++n)
    EXPECT_EQ(int(f.bytes[size_t(n)]), int(std::lround(float(n) / 16.f * 255.f))) << n;
  EXPECT_EQ(int(f.bytes[8]), 128);  // 0.5 stays 128: no sRGB curve on data
  const ImageF back = read_grey(p.string());
  for (int n = 0; n <= 16; ++n)
    EXPECT_NEAR(back.pixels[size_t(n)], float(n) / 16.f, 0.5f / 255.f + 1e-6f) << n;
}

// read_grey of a colour PNG is light, not data: its first channel comes back linear.
TEST(ImageIo, ReadGreyOfColourPngDecodesSrgb) {
  TempDir dir;
  const fs::path p = dir / "colour.png";
  write_png(p.string(), ImageRGB(3, 2, vec3(0.5f, 0.1f, 0.9f)));
  const ImageF back = read_grey(p.string());
  ASSERT_EQ(back.size(), 6u);
  EXPECT_NEAR(srgb_encode(back.pixels[0]), srgb_encode(0.5f), 0.5f / 255.f + 1e-6f);
}

TEST(ImageIo, GreyPngClampsScaledValues) {
  TempDir dir;
  ImageF img(4, 1);
  img.pixels = {-1.f, 3.f, std::numeric_limits<float>::quiet_NaN(), 0.25f};
  const fs::path p = dir / "clamp.png";
  write_png(p.string(), img, 2.f);
  const RawFile f = read_bytes(p);
  EXPECT_EQ(f.bytes, (std::vector<uint8_t>{0, 255, 0, 128}));
}

TEST(ImageIo, WritesLeaveNoTemporaryFiles) {
  TempDir dir;
  const ImageRGB img = gradient(8, 8);
  ImageF grey(8, 8, 0.5f);
  write_exr((dir / "a.exr").string(), img);
  write_exr((dir / "a.y.exr").string(), grey);
  write_png((dir / "a.png").string(), img);
  write_png((dir / "a.spp.png").string(), grey);
  write_exr((dir / "a.exr").string(), img);  // its own file: replaced in place
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"a.exr", "a.png", "a.spp.png", "a.y.exr"}));
}

// Without overwriting allowed, a file that was there before the process started is kept (and
// the temporary removed); one the process wrote itself may be written again; with it allowed,
// any file is replaced.
TEST(ImageIo, ExistingFilesAreKeptUnlessOverwritingIsAllowed) {
  TempDir dir;
  const std::string theirs = (dir / "theirs.png").string();
  { std::ofstream(theirs) << "the user's file"; }
  ASSERT_FALSE(overwrite_allowed());  // the default
  try {
    write_png(theirs, gradient(4, 4));
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(theirs + "\": the file exists (--force overwrites it)"),
              std::string::npos)
        << e.what();
  }
  std::ifstream in(theirs);
  std::string kept((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(kept, "the user's file");
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"theirs.png"}));  // no temporary left

  const std::string ours = (dir / "ours.exr").string();
  write_exr(ours, gradient(4, 4));
  write_exr(ours, gradient(8, 8));  // ours: may be rewritten
  EXPECT_EQ(read_rgb(ours).width, 8);

  set_overwrite_allowed(true);
  write_png(theirs, gradient(4, 4));
  set_overwrite_allowed(false);
  EXPECT_EQ(read_rgb(theirs).width, 4);
}

TEST(ImageIo, MissingDirectoryThrowsNamingThePath) {
  TempDir dir;
  const std::string p = (dir / "no" / "such" / "dir" / "x.exr").string();
  try {
    write_exr(p, gradient(4, 4));
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "no"));
  EXPECT_TRUE(dir.entries().empty());
}

TEST(ImageIo, UnwritableDirectoryThrowsNamingThePath) {
  // /proc refuses new files even to root, unlike a chmod-ed directory.
  const std::string p = "/proc/selective-io-test.png";
  try {
    write_png(p, gradient(4, 4));
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(p));
}

TEST(ImageIo, FailedRenameRemovesTheTemporary) {
  TempDir dir;
  // A non-empty directory under the target name: the temporary is written, the rename fails.
  fs::create_directories(dir / "x.exr");
  std::ofstream(dir / "x.exr" / "keep").put('k');
  const std::string p = (dir / "x.exr").string();
  try {
    write_exr(p, gradient(4, 4));
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"x.exr"}));
  EXPECT_TRUE(fs::exists(dir / "x.exr" / "keep"));
}

TEST(ImageIo, EmptyImageIsRefused) {
  TempDir dir;
  EXPECT_THROW(write_png((dir / "e.png").string(), ImageRGB{}), IoError);
  EXPECT_TRUE(dir.entries().empty());
}

TEST(ImageIo, ReadErrorsNameThePath) {
  TempDir dir;
  const std::string missing = (dir / "missing.exr").string();
  try {
    read_rgb(missing);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  const std::string text = (dir / "text.png").string();
  std::ofstream(text) << "not an image\n";
  EXPECT_THROW(read_grey(text), IoError);
}

TEST(ImageIo, EnsureParentDirCreatesAndReports) {
  TempDir dir;
  const std::string p = (dir / "a" / "b" / "c.exr").string();
  ensure_parent_dir(p);
  EXPECT_TRUE(fs::is_directory(dir / "a" / "b"));
  ensure_parent_dir(p);                         // existing is fine
  ensure_parent_dir("relative-name-only.exr");  // no parent: nothing to do

  std::ofstream(dir / "file").put('f');
  const std::string under_file = (dir / "file" / "x.exr").string();
  try {
    ensure_parent_dir(under_file);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(under_file), std::string::npos) << e.what();
  }
}

// scancel sends SIGTERM, Ctrl-C SIGINT, a closed terminal SIGHUP: for each, a writer's
// temporary marked in flight is removed before the process ends by the signal (the child's exit
// status names the signal, as without the handler).
class TerminationSignal : public ::testing::TestWithParam<int> {};

TEST_P(TerminationSignal, RemovesTemporariesInFlight) {
  const int sig = GetParam();
  const fs::path dir = fs::temp_directory_path() /
                       ("selective-signal-" + std::to_string(sig) + "-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string in_flight = (dir / ".f.tmp-1-0.exr").string();
  const std::string done = (dir / ".g.tmp-1-1.exr").string();
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    sel::remove_temporaries_on_termination();
    std::ofstream(done) << "finished and unmarked";
    { const sel::InFlightTemporary finished(done); }
    std::ofstream(in_flight) << "half an image";
    const sel::InFlightTemporary marked(in_flight);
    ::raise(sig);
    _exit(3);  // not reached
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << "status " << status;
  EXPECT_FALSE(fs::exists(in_flight));
  EXPECT_TRUE(fs::exists(done)) << "only temporaries in flight are removed";
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(ImageIo, TerminationSignal, ::testing::Values(SIGTERM, SIGINT, SIGHUP),
                         [](const ::testing::TestParamInfo<int>& i) {
                           return std::string(i.param == SIGTERM  ? "SIGTERM"
                                              : i.param == SIGINT ? "SIGINT"
                                                                  : "SIGHUP");
                         });
