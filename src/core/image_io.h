// Image files through OpenImageIO. Kept apart from image.h so that code which only computes on
// images does not link OpenImageIO (it costs ~0.5 s of start-up per binary).
//
// Every writer writes to a temporary file beside the target and renames it into place, so a
// crash or a kill never leaves a half-written image under the final name.
#pragma once

#include <stdexcept>
#include <string>

#include "core/colour.h"
#include "core/image.h"
#include "core/texture.h"

namespace sel {

class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};


void write_exr(const std::string& path, const ImageRGB& image);  // linear float32 RGB
void write_exr(const std::string& path, const ImageF& image);    // float32 single channel "Y"
// Float32 channels of one size: `names[k]` is the k-th channel, `planes[k]` its pixels. Throws
// IoError when the sizes differ.
void write_exr_channels(const std::string& path, int width, int height,
                        const std::vector<std::string>& names,
                        const std::vector<const float*>& planes);
void write_png(const std::string& path, const ImageRGB& image);  // clamped, sRGB-encoded, 8 bit
// Grey PNG of value * scale, clamped to [0,1], written without a transfer function (data, not
// light).
void write_png(const std::string& path, const ImageF& image, float scale = 1.f);

// EXR/HDR read as linear; 8-bit formats (PNG, JPEG) are decoded from sRGB to linear.
ImageRGB read_rgb(const std::string& path);
ImageF read_grey(const std::string& path);  // first channel
// The named channels of a float image (an EXR written by write_exr_channels), one plane each, in
// the order asked; throws IoError naming the file and the first channel it lacks.
std::vector<ImageF> read_channels(const std::string& path, const std::vector<std::string>& names);
// Width and height from the file's header, without decoding the pixels (IoError as read_rgb).
struct ImageSize {
  int width = 0, height = 0;
};
ImageSize read_image_size(const std::string& path);

// A PNG or JPEG file's bytes (as a glTF's image holds them) decoded to 8-bit RGBA, its codes
// kept as they are (glTF's colour textures are sRGB whatever the file says). Grey becomes RGB,
// a missing alpha 255; 16-bit files are rounded to 8 bits. At most kMaxTextureSide texels a side
// and kMaxTexels in all, checked from the header before anything is decoded. Returns false
// with *error saying why (format, size, a corrupt file).
constexpr int kMaxTextureSide = 32768;
constexpr size_t kMaxTexels = size_t(1) << 28;
bool decode_image(const unsigned char* data, size_t size, DecodedImage* out, std::string* error);

// The temporary a writer uses for `target` before renaming it into place:
// ".<stem>.tmp-<host>-<pid>-<random><ext>" in the same directory (rename() is then atomic;
// hidden, so a crash leaves nothing that looks like a result; the extension kept for
// OpenImageIO; host and pid name the writer, the random part keeps writers of one pid apart).
std::string temporary_path_for(const std::string& target);
// Removes the temporaries of `target` that writers which are gone left behind: those of this
// host whose pid no longer runs (kill(pid, 0) fails with ESRCH). A live process's temporary,
// one of another host, and any other file are kept, so concurrent --resume runs on one folder
// do not delete each other's files.
void remove_stale_temporaries(const std::string& target);

// Writes `size` bytes to `path` through a temporary: every write, the fsync and the close of
// the temporary are checked, then it is renamed into place (commit_temporary's rule) and the
// folder is synced. Any failure removes the temporary and throws IoError naming `path`. The
// image writers above and the text files of the commands all go through here.
void write_file_atomic(const std::string& path, const void* data, size_t size);

// A termination signal (SIGTERM from scancel or kill, SIGINT, SIGHUP) while a writer has its
// temporary open would leave the temporary behind. This installs handlers (once, for the whole
// process) that remove every temporary being written at that moment and then end the process as
// the signal would have. The final names are never partial either way (rename); this keeps the
// folder free of hidden leftovers too. SIGKILL cannot be caught: --resume removes what it leaves.
void remove_temporaries_on_termination();
// Marks `temporary` as being written for the handlers above, until destroyed. Up to 32 at once
// (more are not marked: only a signal at that moment would then leave one behind).
class InFlightTemporary {
 public:
  explicit InFlightTemporary(const std::string& temporary);
  ~InFlightTemporary();
  InFlightTemporary(const InFlightTemporary&) = delete;
  InFlightTemporary& operator=(const InFlightTemporary&) = delete;

 private:
  int slot_ = -1;
};

// Whether the writers may replace an existing file. Off by default: then a write whose target
// exists fails with an IoError naming it, and the final rename refuses to replace a file that
// appeared meanwhile (renameat2 with RENAME_NOREPLACE), so nothing the user has is lost. The
// commands turn it on for --force and --resume. A file this process wrote itself may always be
// written again (bench rewrites its table after every scene).
void set_overwrite_allowed(bool allowed);
bool overwrite_allowed();
// Renames a finished temporary onto `target` under that rule; removes the temporary and throws
// IoError naming `target` when it cannot.
void commit_temporary(const std::string& temporary, const std::string& target);

// Creates the parent directory of `path` if needed; throws IoError naming the path if it cannot.
void ensure_parent_dir(const std::string& path);

}  // namespace sel
