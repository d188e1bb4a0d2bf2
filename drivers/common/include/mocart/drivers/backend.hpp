// What a driver folder provides to the shared driver main: its device backend for a configuration.
#pragma once

#include "mocart/config.hpp"
#include "mocart/drivers/device.hpp"

#include <memory>
#include <string>

namespace mocart::drivers {

struct Backend {
  std::unique_ptr<ByteSource> source;    ///< a byte stream (serial, socket, pipe) ...
  std::unique_ptr<ByteDecoder> decoder;  ///< ... and its protocol
  std::unique_ptr<Source> messages;      ///< or ready messages (a file replayed as a live stream)
  std::string raw_channel;               ///< "" = no raw capture
};

/// Command-line overrides of the session file's `drivers.<sensor>` section.
struct DeviceOverrides {
  std::string device;  ///< serial device, file, or host:port
  int baud = 0;
  bool raw = false;
};

/// Each driver defines this (drivers/<sensor>/backend.cpp). Throws ConfigError naming the key on bad settings.
Backend makeBackend(const SessionConfig& cfg, const DeviceOverrides& o);

/// Mocap files (C3D, TRC) replayed as a live stream (drivers/mocap).
Backend makeFileBackend(const MocapDeviceConfig& m, const std::string& config_file);

/// The serial byte source every serial device uses.
std::unique_ptr<ByteSource> makeSerialSource(const std::string& device, int baud, const std::string& protocol,
                                             std::function<void(class SerialPort&)> on_open = {});

}  // namespace mocart::drivers
