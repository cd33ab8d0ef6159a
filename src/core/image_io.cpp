#include "core/image_io.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <system_error>

namespace sel {

namespace fs = std::filesystem;

namespace {

// Files larger than this are refused before anything is allocated: 2^28 pixels is 16x the
// largest render the scene format allows (2^26) and still fits a float RGB buffer in 3 GiB.
constexpr int64_t kMaxReadPixels = int64_t(1) << 28;
constexpr int kMaxReadSide = 1 << 16;

std::string quoted(const std::string& s) { return "\"" + s + "\""; }

std::string oiio_error(const OIIO::ImageOutput* out) {
  std::string msg = out ? out->geterror() : std::string();
  if (msg.empty()) msg = OIIO::geterror();
  if (msg.empty()) msg = "unknown OpenImageIO error";
  // OIIO messages sometimes end in a newline; the caller prints ours on one line.
  while (!msg.empty() && (msg.back() == '\n' || msg.back() == '\r')) msg.pop_back();
  return msg;
}

// OIIO's message on one line: newlines become spaces, trailing ones go.
std::string one_line(std::string msg) {
  while (!msg.empty() && (msg.back() == '\n' || msg.back() == '\r')) msg.pop_back();
  std::replace(msg.begin(), msg.end(), '\n', ' ');
  return msg.empty() ? "unknown OpenImageIO error" : msg;
}

// A temporary's name carries its writer: host and pid say whether the writer still runs (so
// remove_stale_temporaries leaves a live run's file alone, also one on another node of a shared
// folder), and a random part keeps two writers apart that see the same pid (threads of one
// process, or pid namespaces of containers).
std::string host_tag() {
  char host[256] = {};
  if (::gethostname(host, sizeof(host) - 1) != 0) return "host";
  std::string tag(host, ::strnlen(host, sizeof(host)));
  if (tag.size() > 32) tag.resize(32);
  // Only letters, digits and '_': the clean-up splits the name at its dashes.
  for (char& c : tag)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return tag.empty() ? "host" : tag;
}

const std::string& this_host() {
  static const std::string host = host_tag();
  return host;
}

std::string random_hex() {
  static std::atomic<uint64_t> counter{0};
  static const uint64_t seed = [] {
    std::random_device rd;
    return (uint64_t(rd()) << 32) ^ rd();
  }();
  // splitmix64 of seed + counter: distinct per call, unpredictable across processes.
  uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (counter.fetch_add(1) + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(z));
  return buf;
}

fs::path temp_path_for(const fs::path& target) {
  std::string name = ".";
  name += target.stem().string();
  name += ".tmp-";
  name += this_host();
  name += "-";
  name += std::to_string(::getpid());
  name += "-";
  name += random_hex();
  name += target.extension().string();
  return target.parent_path() / name;
}

void remove_quietly(const fs::path& p) {
  std::error_code ec;
  fs::remove(p, ec);
}

// Renames `temporary` onto `target` (commit_temporary's rule) and syncs the folder's entry.
void rename_into_place(const std::string& temporary, const std::string& target);

// Writes `size` bytes to `fd`, retrying short writes; false with errno set when one fails.
bool write_all(int fd, const unsigned char* data, size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data += n;
    size -= size_t(n);
  }
  return true;
}

// The file's bytes, written by OpenImageIO into memory: its writers lose the error of the last
// flush of a file (fclose), so they never touch the disk; write_file_atomic checks every step.
bool encode_image(const std::string& name, int width, int height, int channels,
                  OIIO::TypeDesc type, const void* data, const std::vector<std::string>& names,
                  const char* colour_space, std::vector<unsigned char>* bytes,
                  std::string* reason) {
  // Declared first so that it outlives the writer that holds a pointer to it.
  OIIO::Filesystem::IOVecOutput memory(*bytes);
  auto out = OIIO::ImageOutput::create(name);
  if (!out) {
    *reason = oiio_error(nullptr);
    return false;
  }
  if (!out->supports("ioproxy")) {
    *reason = "OpenImageIO cannot write this format to memory";
    return false;
  }
  OIIO::ImageSpec spec(width, height, channels, type);
  spec.channelnames = names;
  if (colour_space) spec.attribute("oiio:ColorSpace", colour_space);
  bool ok = out->set_ioproxy(&memory) && out->open(name, spec);
  ok = ok && out->write_image(type, data);
  // close() writes the file's last part (EXR's offset table, PNG's end); has_error() catches
  // a failure a call reported only as a message.
  const bool closed = out->close();
  if (ok && (!closed || out->has_error())) ok = false;
  if (!ok) *reason = oiio_error(out.get());
  return ok;
}

// Writes `data` (tightly packed, `channels` per pixel, of `type`) to `path` via a temporary.
void write_atomic(const std::string& path, int width, int height, int channels, OIIO::TypeDesc type,
                  const void* data, const std::vector<std::string>& channel_names,
                  const char* colour_space) {
  if (width <= 0 || height <= 0)
    throw IoError("cannot write " + quoted(path) + ": the image is empty");
  std::vector<unsigned char> bytes;
  std::string reason;
  // The name only tells OpenImageIO the format: nothing is opened under it.
  if (!encode_image(path, width, height, channels, type, data, channel_names, colour_space,
                    &bytes, &reason))
    throw IoError("cannot write " + quoted(path) + ": " + reason);
  write_file_atomic(path, bytes.data(), bytes.size());
}

std::atomic<bool> g_overwrite_allowed{false};
std::mutex g_written_mutex;
std::set<std::string> g_written;  // targets this process committed

uint8_t to_u8(float encoded) {
  // NaN fails both comparisons and lands on 0, as documented for PNG output.
  const float c = encoded > 0.f ? (encoded < 1.f ? encoded : 1.f) : 0.f;
  return static_cast<uint8_t>(c * 255.f + 0.5f);
}

float clamp01(float v) { return v > 0.f ? (v < 1.f ? v : 1.f) : 0.f; }  // NaN -> 0

struct RawImage {
  int width = 0;
  int height = 0;
  int channels = 0;   // channels read into `pixels`
  bool srgb = false;  // values are sRGB-encoded and must be decoded to linear
  std::vector<float> pixels;
};

// Opens `path` and checks its size against the readers' limits.
// libpng prints a damaged file's errors straight to stderr ("libpng error: IDAT: ..."), and
// OpenImageIO prints at exit the errors nobody fetched. Our message already says what went
// wrong, once, so stderr is muted while a file is decoded (from the first reader in to the last
// out, so readers on several threads nest) and every failure's error is fetched.
class MutedStderr {
 public:
  MutedStderr() {
    std::lock_guard<std::mutex> lock(mutex());
    if (count()++ > 0) return;
    std::fflush(stderr);
    saved() = ::dup(STDERR_FILENO);
    const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
    if (saved() >= 0 && null >= 0) ::dup2(null, STDERR_FILENO);
    if (null >= 0) ::close(null);
  }
  ~MutedStderr() {
    std::lock_guard<std::mutex> lock(mutex());
    if (--count() > 0) return;
    if (saved() >= 0) {
      ::dup2(saved(), STDERR_FILENO);
      ::close(saved());
    }
  }
  MutedStderr(const MutedStderr&) = delete;
  MutedStderr& operator=(const MutedStderr&) = delete;

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static int& count() {
    static int n = 0;
    return n;
  }
  static int& saved() {
    static int fd = -1;
    return fd;
  }
};

std::unique_ptr<OIIO::ImageInput> open_checked(const std::string& path) {
  std::unique_ptr<OIIO::ImageInput> in;
  {
    const MutedStderr muted;
    in = OIIO::ImageInput::open(path);
  }
  if (!in) {
    const std::string msg = OIIO::geterror();
    throw IoError("cannot read " + quoted(path) + ": " + (msg.empty() ? "cannot open" : one_line(msg)));
  }
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth != 1 ||
      spec.width > kMaxReadSide || spec.height > kMaxReadSide ||
      int64_t(spec.width) * spec.height > kMaxReadPixels)
    throw IoError("cannot read " + quoted(path) + ": unsupported image size " +
                  std::to_string(spec.width) + "x" + std::to_string(spec.height) + "x" +
                  std::to_string(spec.nchannels));
  return in;
}

// Reads the first `max_channels` channels as float.
RawImage read_raw(const std::string& path, int max_channels, bool single_channel_is_data) {
  auto in = open_checked(path);
  const OIIO::ImageSpec& spec = in->spec();

  RawImage img;
  img.width = spec.width;
  img.height = spec.height;
  img.channels = std::min(spec.nchannels, max_channels);

  // Integer formats hold display-referred (sRGB) values unless the file says it is linear. A
  // one-channel integer file read as grey is taken as data: write_png(ImageF) writes maps
  // without a transfer function, and OpenImageIO reports every untagged PNG as "sRGB", so the
  // tag cannot tell a map from a grey photograph.
  const std::string cs = spec.get_string_attribute("oiio:ColorSpace");
  const bool integer = spec.format.basetype == OIIO::TypeDesc::UINT8 ||
                       spec.format.basetype == OIIO::TypeDesc::UINT16;
  const bool tagged_linear = OIIO::Strutil::iequals(cs, "linear");
  img.srgb = integer && !tagged_linear && !(single_channel_is_data && spec.nchannels == 1);

  img.pixels.resize(size_t(img.width) * size_t(img.height) * size_t(img.channels));
  // A truncated JPEG or PNG decodes "successfully" with the missing rows grey, and says so only
  // as an error message left on the reader: a picture with one is refused, not used.
  bool read = false;
  {
    const MutedStderr muted;
    read = in->read_image(0, 0, 0, img.channels, OIIO::TypeDesc::FLOAT, img.pixels.data());
  }
  if (!read || in->has_error()) {
    const std::string msg = one_line(in->geterror());  // a damaged file's errors, one line
    {
      // Closing a damaged file raises more errors, which the reader would print as it goes.
      const MutedStderr muted;
      in.reset();
      OIIO::geterror();  // the global copy: fetched, so not printed at exit
    }
    throw IoError("cannot read " + quoted(path) + ": " + (msg.empty() ? "cannot decode" : msg));
  }
  in->close();
  return img;
}

}  // namespace

std::vector<ImageF> read_channels(const std::string& path, const std::vector<std::string>& names) {
  auto in = open_checked(path);
  const OIIO::ImageSpec& spec = in->spec();
  const size_t n = size_t(spec.width) * size_t(spec.height), nc = size_t(spec.nchannels);
  std::vector<float> all(n * nc);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data())) {
    std::string msg = in->geterror();
    while (!msg.empty() && msg.back() == '\n') msg.pop_back();
    throw IoError("cannot read " + quoted(path) + ": " + msg);
  }
  std::vector<ImageF> planes;
  for (const std::string& name : names) {
    const int c = spec.channelindex(name);
    if (c < 0) throw IoError(quoted(path) + " has no channel \"" + name + "\"");
    ImageF p(spec.width, spec.height);
    for (size_t i = 0; i < n; ++i) p.pixels[i] = all[i * nc + size_t(c)];
    planes.push_back(std::move(p));
  }
  in->close();
  return planes;
}

void write_exr(const std::string& path, const ImageRGB& image) {
  static_assert(sizeof(vec3) == 3 * sizeof(float), "vec3 must be three packed floats");
  write_atomic(path, image.width, image.height, 3, OIIO::TypeDesc::FLOAT, image.pixels.data(),
               {"R", "G", "B"}, nullptr);
}

void write_exr(const std::string& path, const ImageF& image) {
  write_atomic(path, image.width, image.height, 1, OIIO::TypeDesc::FLOAT, image.pixels.data(),
               {"Y"}, nullptr);
}

void write_exr_channels(const std::string& path, int width, int height,
                        const std::vector<std::string>& names,
                        const std::vector<const float*>& planes) {
  if (names.size() != planes.size() || names.empty())
    throw IoError("cannot write " + quoted(path) + ": channel names and planes differ");
  const size_t n = size_t(std::max(width, 0)) * size_t(std::max(height, 0)), nc = names.size();
  std::vector<float> interleaved(n * nc);
  for (size_t c = 0; c < nc; ++c)
    for (size_t i = 0; i < n; ++i) interleaved[i * nc + c] = planes[c][i];
  write_atomic(path, width, height, int(nc), OIIO::TypeDesc::FLOAT, interleaved.data(), names,
               nullptr);
}

void write_png(const std::string& path, const ImageRGB& image) {
  std::vector<uint8_t> bytes(image.size() * 3);
  for (size_t i = 0; i < image.size(); ++i) {
    const vec3& c = image.pixels[i];
    bytes[3 * i + 0] = to_u8(srgb_encode(clamp01(c.r)));
    bytes[3 * i + 1] = to_u8(srgb_encode(clamp01(c.g)));
    bytes[3 * i + 2] = to_u8(srgb_encode(clamp01(c.b)));
  }
  write_atomic(path, image.width, image.height, 3, OIIO::TypeDesc::UINT8, bytes.data(),
               {"R", "G", "B"}, "sRGB");
}

void write_png(const std::string& path, const ImageF& image, float scale) {
  std::vector<uint8_t> bytes(image.size());
  for (size_t i = 0; i < image.size(); ++i) bytes[i] = to_u8(image.pixels[i] * scale);
  write_atomic(path, image.width, image.height, 1, OIIO::TypeDesc::UINT8, bytes.data(), {"Y"},
               nullptr);
}

ImageRGB read_rgb(const std::string& path) {
  RawImage raw = read_raw(path, 3, false);
  ImageRGB img(raw.width, raw.height);
  const int nc = raw.channels;
  for (size_t i = 0; i < img.size(); ++i) {
    const float* p = &raw.pixels[i * size_t(nc)];
    // One or two channels (grey, grey + alpha) are grey.
    vec3 c = nc >= 3 ? vec3(p[0], p[1], p[2]) : vec3(p[0]);
    if (raw.srgb) c = vec3(srgb_decode(c.r), srgb_decode(c.g), srgb_decode(c.b));
    img.pixels[i] = c;
  }
  return img;
}

bool decode_image(const unsigned char* data, size_t size, DecodedImage* out, std::string* error) {
  // By signature, not by a name or MIME type the file may get wrong.
  const char* name = nullptr;
  if (size >= 8 && std::memcmp(data, "\x89PNG\r\n\x1a\n", 8) == 0) name = "texture.png";
  if (size >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF) name = "texture.jpg";
  if (!name) {
    *error = "not a PNG or JPEG image";
    return false;
  }
  OIIO::Filesystem::IOMemReader reader(data, size);
  auto in = OIIO::ImageInput::open(name, nullptr, &reader);
  if (!in) {
    *error = "cannot decode: " + one_line(OIIO::geterror());
    return false;
  }
  const OIIO::ImageSpec spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.width > kMaxTextureSide ||
      spec.height > kMaxTextureSide || size_t(spec.width) * size_t(spec.height) > kMaxTexels) {
    *error = "image of " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
             " texels is too large (at most " + std::to_string(kMaxTextureSide) + " a side)";
    return false;
  }
  const int nc = std::clamp(spec.nchannels, 1, 4);
  std::vector<uint8_t> raw(size_t(spec.width) * size_t(spec.height) * size_t(nc));
  if (!in->read_image(0, 0, 0, nc, OIIO::TypeDesc::UINT8, raw.data())) {
    *error = "cannot decode: " + one_line(in->geterror());
    return false;
  }
  out->width = spec.width;
  out->height = spec.height;
  const size_t n = size_t(spec.width) * size_t(spec.height);
  out->rgba.resize(n * 4);
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* p = &raw[i * size_t(nc)];
    uint8_t* q = &out->rgba[i * 4];
    const bool grey = nc <= 2;
    q[0] = p[0];
    q[1] = grey ? p[0] : p[1];
    q[2] = grey ? p[0] : p[2];
    q[3] = nc == 2 ? p[1] : nc == 4 ? p[3] : 255;
  }
  return true;
}

ImageSize read_image_size(const std::string& path) {
  auto in = open_checked(path);
  const ImageSize size{in->spec().width, in->spec().height};
  in->close();
  return size;
}

ImageF read_grey(const std::string& path) {
  RawImage raw = read_raw(path, 1, true);
  ImageF img(raw.width, raw.height);
  for (size_t i = 0; i < img.size(); ++i)
    img.pixels[i] = raw.srgb ? srgb_decode(raw.pixels[i]) : raw.pixels[i];
  return img;
}

void ensure_parent_dir(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec)
    throw IoError("cannot create directory " + quoted(parent.string()) + " for " + quoted(path) +
                  ": " + ec.message());
  if (!fs::is_directory(parent, ec))
    throw IoError("cannot create directory " + quoted(parent.string()) + " for " + quoted(path) +
                  ": a file of that name exists");
}

namespace {

// The temporaries being written, for the signal handler: fixed slots of plain characters (a
// handler may not allocate or lock). state: 0 free, 1 being filled, 2 in use.
struct TemporarySlot {
  std::atomic<int> state{0};
  char path[4096];
};
constexpr int kTemporarySlots = 32;
TemporarySlot g_temporaries[kTemporarySlots];

void remove_temporaries_and_end(int sig) {
  for (TemporarySlot& s : g_temporaries)
    if (s.state.load() == 2) ::unlink(s.path);  // async-signal-safe
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

}  // namespace

InFlightTemporary::InFlightTemporary(const std::string& temporary) {
  if (temporary.size() >= sizeof(TemporarySlot::path)) return;
  for (int i = 0; i < kTemporarySlots; ++i) {
    int free_state = 0;
    if (!g_temporaries[i].state.compare_exchange_strong(free_state, 1)) continue;
    std::memcpy(g_temporaries[i].path, temporary.c_str(), temporary.size() + 1);
    g_temporaries[i].state.store(2);
    slot_ = i;
    return;
  }
}

InFlightTemporary::~InFlightTemporary() {
  if (slot_ >= 0) g_temporaries[slot_].state.store(0);
}

void remove_temporaries_on_termination() {
  static std::once_flag once;
  std::call_once(once, [] {
    struct sigaction sa = {};
    sa.sa_handler = remove_temporaries_and_end;
    sigemptyset(&sa.sa_mask);
    for (int sig : {SIGTERM, SIGINT, SIGHUP}) ::sigaction(sig, &sa, nullptr);
  });
}

void set_overwrite_allowed(bool allowed) { g_overwrite_allowed = allowed; }
bool overwrite_allowed() { return g_overwrite_allowed; }

namespace {

// fsync of a file or folder; false with errno set when it fails.
bool sync_path(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  const int err = errno;
  ::close(fd);
  errno = err;
  return ok;
}

}  // namespace

void commit_temporary(const std::string& temporary, const std::string& target) {
  // The data reaches the disk before the name does, and the folder's entry after the rename:
  // a power cut leaves the old file or the whole new one, never an empty or partial one under
  // the final name.
  if (!sync_path(temporary, O_RDONLY)) {
    const int err = errno;
    remove_quietly(temporary);
    throw IoError("cannot write " + quoted(target) + ": " + std::strerror(err));
  }
  rename_into_place(temporary, target);
}

namespace {

void rename_into_place(const std::string& temporary, const std::string& target) {
  {
    // Held over the rename only: the check of the written set and the rename must not be split.
    std::lock_guard<std::mutex> lock(g_written_mutex);
    const int rc =
        g_overwrite_allowed || g_written.count(target)
            ? ::rename(temporary.c_str(), target.c_str())
            : ::renameat2(AT_FDCWD, temporary.c_str(), AT_FDCWD, target.c_str(), RENAME_NOREPLACE);
    if (rc != 0) {
      const int err = errno;
      remove_quietly(temporary);
      throw IoError("cannot write " + quoted(target) + ": " +
                    (err == EEXIST ? std::string("the file exists (--force overwrites it)")
                                   : std::string(std::strerror(err))));
    }
    g_written.insert(target);
  }
  // Until the folder is synced the new name may not survive a power cut: a frame whose stats
  // say complete must have it, so a failure here is the write's failure too.
  const std::string folder = fs::path(target).parent_path().string();
  if (!sync_path(folder.empty() ? "." : folder, O_RDONLY | O_DIRECTORY))
    throw IoError("cannot write " + quoted(target) + ": cannot sync its folder: " +
                  std::strerror(errno));
}

}  // namespace

void write_file_atomic(const std::string& path, const void* data, size_t size) {
  const std::string temp = temp_path_for(fs::path(path)).string();
  const InFlightTemporary in_flight(temp);
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  // Nothing was created, but the message must name the target, not the temporary.
  if (fd < 0) throw IoError("cannot write " + quoted(path) + ": " + std::strerror(errno));
  // Each step's error counts: a write, the fsync (a full disk or a lost write-back shows up
  // there), and the close (some file systems, NFS among them, report it only there).
  bool ok = write_all(fd, static_cast<const unsigned char*>(data), size) && ::fsync(fd) == 0;
  int err = errno;
  if (::close(fd) != 0 && ok) {
    ok = false;
    err = errno;
  }
  if (!ok) {
    remove_quietly(temp);
    throw IoError("cannot write " + quoted(path) + ": " + std::strerror(err));
  }
  rename_into_place(temp, path);
}

std::string temporary_path_for(const std::string& target) {
  return temp_path_for(fs::path(target)).string();
}

namespace {

// Whether the temporary named "<host>-<pid>-<random>" (`middle`) belongs to a writer that is
// gone: one of this host whose pid no longer runs. Another host's cannot be told, and a name of
// another shape is not a temporary of ours: both are kept. Names from before the host was added
// ("<pid>-<n>") count as this host's.
bool writer_is_gone(std::string_view middle) {
  const size_t last = middle.rfind('-');
  if (last == std::string_view::npos || last + 1 >= middle.size()) return false;
  const std::string_view random = middle.substr(last + 1), rest = middle.substr(0, last);
  const size_t before = rest.rfind('-');
  const std::string_view pid_text = before == std::string_view::npos ? rest : rest.substr(before + 1);
  const std::string_view host =
      before == std::string_view::npos ? std::string_view(this_host()) : rest.substr(0, before);
  if (random.find_first_not_of("0123456789abcdef") != std::string_view::npos) return false;
  if (pid_text.empty() || pid_text.size() > 9 ||
      pid_text.find_first_not_of("0123456789") != std::string_view::npos)
    return false;
  if (host != this_host()) return false;
  const pid_t pid = static_cast<pid_t>(std::stol(std::string(pid_text)));
  // EPERM: the process runs under another user; only ESRCH says it is gone.
  return pid > 0 && ::kill(pid, 0) != 0 && errno == ESRCH;
}

}  // namespace

void remove_stale_temporaries(const std::string& target) {
  const fs::path t(target);
  // Built by appending: GCC 12 warns (-Wrestrict, a false positive) on "." + ... + ".tmp-".
  std::string prefix = ".";
  prefix += t.stem().string();
  prefix += ".tmp-";
  const std::string ext = t.extension().string();
  const fs::path dir = t.parent_path().empty() ? fs::path(".") : t.parent_path();
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() <= prefix.size() + ext.size() || name.rfind(prefix, 0) != 0 ||
        name.compare(name.size() - ext.size(), ext.size(), ext) != 0)
      continue;
    // Between prefix and extension: <host>-<pid>-<random>, of exactly that shape (another
    // file that happens to share the prefix is not touched).
    const std::string middle = name.substr(prefix.size(), name.size() - prefix.size() - ext.size());
    if (writer_is_gone(middle)) fs::remove(entry.path(), ec);
  }
}

}  // namespace sel
