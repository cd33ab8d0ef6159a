#include "tracer/embree_device.h"

#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <string>

namespace sel {
namespace {

std::mutex g_error_mutex;
std::string g_last_error;

void on_embree_error(void*, RTCError code, const char* message) {
  std::lock_guard<std::mutex> lock(g_error_mutex);
  g_last_error = "Embree error " + std::to_string(int(code)) + ": " + (message ? message : "");
}

}  // namespace

RTCDevice embree_device() {
  static RTCDevice device = [] {
    RTCDevice d = rtcNewDevice(nullptr);
    if (!d) throw std::runtime_error("could not create the Embree device");
    rtcSetDeviceErrorFunction(d, on_embree_error, nullptr);
    return d;
  }();
  return device;
}

void check_embree(const char* what) {
  std::string message;
  {
    std::lock_guard<std::mutex> lock(g_error_mutex);
    message.swap(g_last_error);
  }
  if (rtcGetDeviceError(embree_device()) != RTC_ERROR_NONE || !message.empty())
    throw std::runtime_error(std::string(what) + ": " +
                             (message.empty() ? "Embree reported an error" : message));
}

}  // namespace sel
