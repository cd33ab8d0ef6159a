// core/image_io.h for the selective binary: each function loads selective_image_io.so (and so
// OpenImageIO) on its first call and calls the module's (core/image_io_lazy/module.h), so a command
// that reads or writes no image (--version, help, info) starts without OpenImageIO's ~260
// libraries. Two settings need no image and are kept here until the module is loaded: the
// overwrite rule and the request for the termination handlers (which only remove temporaries,
// and every temporary is made by the module).
#include <dlfcn.h>

#include <filesystem>
#include <mutex>
#include <system_error>

#include "core/image_io_lazy/module.h"

namespace sel {

namespace {

std::mutex g_settings_mutex;  // the two settings below and their hand-over to the module
bool g_overwrite_allowed = false;
bool g_handlers_wanted = false;
const ImageIoTable* g_table = nullptr;  // set once the module is loaded, under the mutex

std::string module_path() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ((ec ? std::filesystem::path(".") : exe.parent_path()) / kImageIoModule).string();
}

const ImageIoTable* open_module() {
  const std::string path = module_path();
  void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle)
    throw IoError("cannot load the image reader and writers: " + std::string(::dlerror()));
  const auto entry =
      reinterpret_cast<const ImageIoTable* (*)()>(::dlsym(handle, "selective_image_io_table"));
  const ImageIoTable* table = entry ? entry() : nullptr;
  if (!table || table->size != sizeof(ImageIoTable))
    throw IoError(path + " is not the image module of this build of selective (rebuild it)");
  std::lock_guard<std::mutex> lock(g_settings_mutex);
  table->set_overwrite_allowed(g_overwrite_allowed);
  if (g_handlers_wanted) table->remove_temporaries_on_termination();
  g_table = table;
  return table;
}

// The module's table, loaded at the first call (thread-safe; a failed load is retried).
const ImageIoTable& io() {
  static const ImageIoTable* table = open_module();
  return *table;
}

}  // namespace

void write_exr(const std::string& path, const ImageRGB& image) { io().write_exr_rgb(path, image); }
void write_exr(const std::string& path, const ImageF& image) { io().write_exr_grey(path, image); }
void write_exr_channels(const std::string& path, int width, int height,
                        const std::vector<std::string>& names,
                        const std::vector<const float*>& planes) {
  io().write_exr_channels(path, width, height, names, planes);
}
void write_png(const std::string& path, const ImageRGB& image) { io().write_png_rgb(path, image); }
void write_png(const std::string& path, const ImageF& image, float scale) {
  io().write_png_grey(path, image, scale);
}
ImageRGB read_rgb(const std::string& path) { return io().read_rgb(path); }
ImageF read_grey(const std::string& path) { return io().read_grey(path); }
std::vector<ImageF> read_channels(const std::string& path, const std::vector<std::string>& names) {
  return io().read_channels(path, names);
}
ImageSize read_image_size(const std::string& path) { return io().read_image_size(path); }

bool decode_image(const unsigned char* data, size_t size, DecodedImage* out, std::string* error) {
  const ImageIoTable* table = nullptr;
  try {
    table = &io();
  } catch (const IoError& e) {
    *error = e.what();
    return false;
  }
  return table->decode_image(data, size, out, error);
}

std::string temporary_path_for(const std::string& target) {
  return io().temporary_path_for(target);
}
void remove_stale_temporaries(const std::string& target) {
  io().remove_stale_temporaries(target);
}

void remove_temporaries_on_termination() {
  std::lock_guard<std::mutex> lock(g_settings_mutex);
  g_handlers_wanted = true;
  if (g_table) g_table->remove_temporaries_on_termination();
}

InFlightTemporary::InFlightTemporary(const std::string& temporary) {
  io().in_flight_construct(this, temporary);
}
InFlightTemporary::~InFlightTemporary() {
  if (slot_ >= 0) io().in_flight_destroy(this);
}

void set_overwrite_allowed(bool allowed) {
  std::lock_guard<std::mutex> lock(g_settings_mutex);
  g_overwrite_allowed = allowed;
  if (g_table) g_table->set_overwrite_allowed(allowed);
}
bool overwrite_allowed() {
  std::lock_guard<std::mutex> lock(g_settings_mutex);
  return g_overwrite_allowed;
}

void commit_temporary(const std::string& temporary, const std::string& target) {
  io().commit_temporary(temporary, target);
}
void ensure_parent_dir(const std::string& path) { io().ensure_parent_dir(path); }
void write_file_atomic(const std::string& path, const void* data, size_t size) {
  io().write_file_atomic(path, data, size);
}

}  // namespace sel
