// Configuration of the real device backends (section `drivers` of the session file; docs/devices.md).
#pragma once

#include <array>
#include <string>

namespace mocart {

struct GyroDeviceConfig {
  std::string protocol = "kvh_format_a";    ///< kvh_format_a | dsp3000
  std::string device = "/dev/mocart-gyro";  ///< serial device (use a udev symlink)
  int baud = 0;                             ///< 0 = the protocol's default (921600 Format A, 38400 DSP-3000)
  double rate_hz = 0;                       ///< device output rate; 0 = default (1000 Format A, 100 DSP-3000)
  std::string output = "rate";              ///< Format A: what the device sends, rate | delta_angle
  std::string units = "rad";                ///< Format A: rad | deg
  std::string axis = "z";                   ///< device axis that is the cart's yaw axis: x | y | z
  double sign = 1.0;                        ///< +1, or -1 if that axis points down
  std::string dsp3000_mode = "rate";        ///< DSP-3000 mode set at start: rate | incremental | integrated
  bool zero_on_start = false;               ///< DSP-3000: send Z (zero the integrated angle) at start
  double max_clock_drift = 1e-4;            ///< rate error of the device's output clock the clock mapping allows
  bool raw_capture = false;                 ///< publish the received bytes on RAW_GYRO
};

struct EncoderDeviceConfig {
  std::string source = "serial";                ///< serial (mocart encoder protocol) | linux_counter
  std::string device = "/dev/mocart-encoders";  ///< serial device
  int baud = 115200;
  std::string counter_dir = "/sys/bus/counter/devices/counter0";  ///< linux_counter: the counter device in sysfs
  std::string left_count = "count0";                              ///< linux_counter: the count of the left wheel
  std::string right_count = "count1";                             ///< linux_counter: the count of the right wheel
  std::string chardev;   ///< linux_counter: /dev/counterN for events; "" = poll sysfs
  double poll_hz = 100;  ///< linux_counter: sysfs poll rate, Hz
  int left_sign = 1;     ///< +1 or -1 so that forward counts up
  int right_sign = 1;
  double max_clock_drift = 1e-4;  ///< device clock drift allowed by the clock mapping (100 ppm)
  bool raw_capture = false;       ///< publish the received bytes on RAW_ENCODERS
};

struct MocapDeviceConfig {
  std::string source = "qtm";                       ///< qtm | c3d | trc
  std::string host = "127.0.0.1";                   ///< qtm: QTM host
  int port = 22223;                                 ///< qtm: little-endian RT port
  std::string component = "3d";                     ///< qtm: 3d | 3dres | 3dnolabels
  std::string file;                                 ///< c3d/trc: the file to replay as a live stream
  double file_speed = 1.0;                          ///< c3d/trc: replay speed factor (0 = as fast as possible)
  std::string file_units = "auto";                  ///< c3d/trc: auto (from the file) | mm | m
  std::array<double, 3> rotation_rpy_deg{0, 0, 0};  ///< mocap frame -> cart frame rotation (roll, pitch, yaw), deg
  std::array<double, 3> translation_m{0, 0, 0};     ///< position of the mocap origin in the cart frame, m
  double max_clock_drift = 1e-4;
  bool raw_capture = false;  ///< qtm: publish the received bytes on RAW_MOCAP
};

struct DriversConfig {
  GyroDeviceConfig gyro;
  EncoderDeviceConfig encoders;
  MocapDeviceConfig mocap;
};

}  // namespace mocart
