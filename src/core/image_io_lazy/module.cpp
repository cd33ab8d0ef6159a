// The table of selective_image_io.so (core/image_io_lazy/module.h): image_io.cpp's functions.
#include "core/image_io_lazy/module.h"

#include <new>

namespace {

void in_flight_construct(sel::InFlightTemporary* p, const std::string& temporary) {
  ::new (static_cast<void*>(p)) sel::InFlightTemporary(temporary);
}
void in_flight_destroy(sel::InFlightTemporary* p) { p->~InFlightTemporary(); }

const sel::ImageIoTable kTable = {
    .write_exr_rgb = &sel::write_exr,
    .write_exr_grey = &sel::write_exr,
    .write_exr_channels = &sel::write_exr_channels,
    .write_png_rgb = &sel::write_png,
    .write_png_grey = &sel::write_png,
    .read_rgb = &sel::read_rgb,
    .read_grey = &sel::read_grey,
    .read_channels = &sel::read_channels,
    .read_image_size = &sel::read_image_size,
    .decode_image = &sel::decode_image,
    .temporary_path_for = &sel::temporary_path_for,
    .remove_stale_temporaries = &sel::remove_stale_temporaries,
    .remove_temporaries_on_termination = &sel::remove_temporaries_on_termination,
    .in_flight_construct = &in_flight_construct,
    .in_flight_destroy = &in_flight_destroy,
    .set_overwrite_allowed = &sel::set_overwrite_allowed,
    .commit_temporary = &sel::commit_temporary,
    .ensure_parent_dir = &sel::ensure_parent_dir,
    .write_file_atomic = &sel::write_file_atomic,
};

}  // namespace

extern "C" __attribute__((visibility("default"))) const sel::ImageIoTable*
selective_image_io_table() {
  return &kTable;
}
