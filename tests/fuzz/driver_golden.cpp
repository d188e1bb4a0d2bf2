// mocart-driver-golden: the golden regression of the real-device decode path. The committed seed corpora of the
// decoder and parser fuzz targets (tests/fuzz/corpus, tests/fuzz/regressions) go through every decoder (KVH Format A,
// DSP-3000, the mocart encoder board, Linux counter events and sysfs lines, QTM) with the fuzz targets' fixed chunk
// and receive-time schedule (decoder_check.hpp), and the C3D/TRC files through the file source with a fixed start.
// Per input and decoder: the count and FNV-1a 64 of channel, utime and bytes of every message, and the decoder's
// counters; then the streams of the fake devices the integration tests use. --check compares with
// tests/golden/drivers.txt exactly; --write rewrites it (explain the diff).
#include "decoder_check.hpp"
#include "decoder_configs.hpp"
#include "fake_qtm_server.hpp"
#include "fake_serial_device.hpp"
#include "golden.hpp"
#include "mocart/io/marker_files.hpp"

#include "mocart/cli.hpp"

#include <CLI/CLI.hpp>

#include <unistd.h>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <tuple>

namespace fs = std::filesystem;
using namespace mocart;
using namespace mocart::drivers;

namespace {

using Bytes = std::vector<uint8_t>;
constexpr int64_t kStart = 1700000000000000;  // file source start, us

Bytes readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// The files of the given folders below root, in name order (a missing folder has none).
std::vector<fs::path> inputs(const fs::path& root, const std::vector<std::string>& dirs) {
  std::vector<fs::path> v;
  for (const auto& d : dirs) {
    if (!fs::is_directory(root / d)) continue;
    for (const auto& e : fs::directory_iterator(root / d)) {
      if (e.is_regular_file() && e.path().filename().string()[0] != '.') v.push_back(fs::relative(e.path(), root));
    }
  }
  std::sort(v.begin(), v.end());
  return v;
}
std::vector<fs::path> seeds(const fs::path& root, const std::string& target) {
  return inputs(root, {"corpus/" + target, "regressions/" + target});
}

void printMessages(std::vector<std::string>& lines, const std::string& id, const std::vector<Outgoing>& msgs) {
  std::map<std::string, golden::ChannelPrint> prints;
  for (const Outgoing& o : msgs) prints[o.channel].add(o.channel, o.utime, o.bytes);
  if (prints.empty()) lines.push_back(id + " no messages");
  for (const auto& [ch, p] : prints) lines.push_back(id + " channel " + ch + " " + p.text());
}

/// input in runDecoder's layout (chunk byte, receive-time step byte, device bytes).
void printDecoder(std::vector<std::string>& lines, const std::string& id, ByteDecoder&& dec, const Bytes& input) {
  std::vector<Outgoing> msgs;
  fuzz::runDecoder(dec, input.data(), input.size(), [&](const Outgoing& o) { msgs.push_back(o); });
  printMessages(lines, id, msgs);
  std::string c =
      id + " counters errors=" + std::to_string(dec.errors()) + " seq_gaps=" + std::to_string(dec.seqGaps());
  for (const auto& [k, v] : dec.counters()) c += " " + k + "=" + std::to_string(v);
  lines.push_back(c);
}

GyroDeviceConfig gyro(const char* protocol, const char* mode) {
  GyroDeviceConfig c;
  c.protocol = protocol;
  c.dsp3000_mode = mode;
  return c;
}

void decoderSeeds(std::vector<std::string>& lines, const fs::path& root) {
  // The decoder targets' seeds: byte 0 picks the configuration, the rest is runDecoder's layout; then the same
  // device bytes fed whole (chunk byte 0).
  using Make = std::function<std::unique_ptr<ByteDecoder>(uint8_t)>;
  const std::vector<std::tuple<std::string, std::string, Make>> decoders = {
      {"gyro_decoders", "gyro", [](uint8_t c) { return makeGyroDecoder(fuzz::gyroConfigFor(c)); }},
      {"encoder_decoders", "encoders", [](uint8_t c) { return fuzz::encoderDecoderFor(c); }},
      {"mocap_decoders", "qtm", [](uint8_t c) { return std::make_unique<QtmDecoder>(fuzz::mocapConfigFor(c)); }},
  };
  for (const auto& [target, name, make] : decoders) {
    for (const auto& f : seeds(root, target)) {
      const Bytes b = readAll(root / f);
      if (b.empty()) continue;
      printDecoder(lines, f.string() + " " + name, std::move(*make(b[0])), Bytes(b.begin() + 1, b.end()));
      if (b.size() < 3) continue;
      Bytes whole{0, b[2]};
      whole.insert(whole.end(), b.begin() + 3, b.end());
      printDecoder(lines, f.string() + " " + name + "_whole", std::move(*make(b[0])), whole);
    }
  }
}

void parserSeeds(std::vector<std::string>& lines, const fs::path& root) {
  // The parser targets' seeds (byte 0 the chunk size, then device bytes) through the decoders of their protocol,
  // with a fixed receive-time step (byte value 5: 486 us per chunk).
  EncoderDeviceConfig events;
  events.left_count = "count0";
  events.right_count = "count1";
  events.chardev = "/dev/counter0";
  MocapDeviceConfig rotated;
  rotated.rotation_rpy_deg = {0, 0, 90};
  rotated.translation_m = {1, -2, 0.5};
  GyroDeviceConfig kvh_deg = gyro("kvh_format_a", "rate");
  kvh_deg.units = "deg";
  kvh_deg.output = "delta_angle";
  kvh_deg.axis = "x";
  kvh_deg.sign = -1;
  using Make = std::function<std::unique_ptr<ByteDecoder>()>;
  const std::vector<std::tuple<std::string, std::string, Make>> parsers = {
      {"kvh_format_a", "kvh_rate", [] { return makeGyroDecoder(gyro("kvh_format_a", "rate")); }},
      {"kvh_format_a", "kvh_delta_deg_x", [&] { return makeGyroDecoder(kvh_deg); }},
      {"dsp3000", "dsp_rate", [] { return makeGyroDecoder(gyro("dsp3000", "rate")); }},
      {"dsp3000", "dsp_incremental", [] { return makeGyroDecoder(gyro("dsp3000", "incremental")); }},
      {"dsp3000", "dsp_integrated", [] { return makeGyroDecoder(gyro("dsp3000", "integrated")); }},
      {"mcu_protocol", "mcu", [] { return std::make_unique<McuDecoder>(EncoderDeviceConfig{}); }},
      {"linux_counter", "counter_events", [&] { return std::make_unique<CounterEventDecoder>(events); }},
      {"linux_counter", "sysfs", [] { return std::make_unique<SysfsDecoder>(EncoderDeviceConfig{}); }},
      {"qtm_protocol", "qtm", [] { return std::make_unique<QtmDecoder>(MocapDeviceConfig{}); }},
      {"qtm_protocol", "qtm_rotated", [&] { return std::make_unique<QtmDecoder>(rotated); }},
  };
  for (const auto& [target, name, make] : parsers) {
    for (const auto& f : seeds(root, target)) {
      const Bytes b = readAll(root / f);
      if (b.empty()) continue;
      Bytes input{b[0], 5};
      input.insert(input.end(), b.begin() + 1, b.end());
      printDecoder(lines, f.string() + " " + name, std::move(*make()), input);
    }
  }
}

void markerFiles(std::vector<std::string>& lines, const fs::path& root) {
  // Marker files through the file source (start fixed), in the mocap frame and rotated. TRC seeds: byte 0 picks
  // the units (fuzz_trc.cpp); C3D seeds are whole files (fuzz_c3d.cpp).
  MocapDeviceConfig rotated;
  rotated.rotation_rpy_deg = {0, 0, 90};
  rotated.translation_m = {1, -2, 0.5};
  const MocapTransform plain{MocapDeviceConfig{}}, turned{rotated};
  std::vector<fs::path> files = inputs(root, {"corpus/trc", "corpus/c3d"});
  files.push_back("../data/c3d/Qualisys.c3d");
  const fs::path tmp = fs::temp_directory_path() / ("mocart_driver_golden_" + std::to_string(::getpid()) + ".trc");
  for (const auto& f : files) {
    MarkerFile mf;
    try {
      if (f.extension() == ".c3d" || f.parent_path().filename() == "c3d") {
        mf = readC3d((root / f).string());
      } else {
        const Bytes b = readAll(root / f);
        if (b.empty()) continue;
        std::ofstream(tmp, std::ios::binary)
            .write(reinterpret_cast<const char*>(b.data()) + 1, static_cast<std::streamsize>(b.size() - 1));
        mf = readTrc(tmp.string(), b[0] % 3 == 0 ? "auto" : b[0] % 3 == 1 ? "mm" : "m");
      }
    } catch (const MarkerFileError&) {
      lines.push_back(f.string() + " file error");
      continue;
    }
    printMessages(lines, f.string() + " file", markerFileEvents(mf, plain, kStart));
    printMessages(lines, f.string() + " file_rotated", markerFileEvents(mf, turned, kStart));
  }
  fs::remove(tmp);
}

void fakeDevices(std::vector<std::string>& lines, const fs::path& root) {
  // What the pty and QTM integration tests stream (mocart-fake-serial, mocart-fake-qtm), through the decoders, whole
  // and in chunks (runDecoder's layout: chunk byte, receive-time step byte 10 = 971 us).
  auto run = [&](const std::string& id, const std::function<std::unique_ptr<ByteDecoder>()>& make,
                 const std::vector<uint8_t>& stream) {
    for (uint8_t chunk : {uint8_t(0), uint8_t(17)}) {
      Bytes input{chunk, 10};
      input.insert(input.end(), stream.begin(), stream.end());
      printDecoder(lines, "fake " + id + " chunk" + std::to_string(chunk), std::move(*make()), input);
    }
  };
  auto serial = [](tools::FakeSerialOptions o, int frames, const char* commands) {
    tools::FakeSerialDevice dev(o);
    dev.command(reinterpret_cast<const uint8_t*>(commands), std::char_traits<char>::length(commands));
    Bytes b;
    for (int k = 0; k < frames; ++k) {
      const auto f = dev.next();
      b.insert(b.end(), f.begin(), f.end());
    }
    return b;
  };
  tools::FakeSerialOptions kvh;
  kvh.rate = 1000;
  kvh.garbage_every = 7;
  kvh.bad_crc_every = 11;
  kvh.seed = 3;
  GyroDeviceConfig kvh_cfg = gyro("kvh_format_a", "rate");
  run(
      "kvh_format_a", [&] { return makeGyroDecoder(kvh_cfg); }, serial(kvh, 400, ""));
  for (const char* mode : {"rate", "incremental", "integrated"}) {
    tools::FakeSerialOptions dsp;
    dsp.protocol = "dsp3000";
    dsp.yaw_rate = 0.2;
    const char* cmd = mode[0] == 'r' ? "R" : mode[0] == 'i' && mode[2] == 'c' ? "A" : "PZ";
    GyroDeviceConfig c = gyro("dsp3000", mode);
    run(
        std::string("dsp3000_") + mode, [&] { return makeGyroDecoder(c); }, serial(dsp, 200, cmd));
  }
  tools::FakeSerialOptions mcu;
  mcu.protocol = "mcu";
  mcu.speed_mps = 1.2;
  run(
      "mcu", [] { return std::make_unique<McuDecoder>(EncoderDeviceConfig{}); }, serial(mcu, 300, ""));
  // The QTM session of the C3D file in each component (handshake replies included, as the client sees them).
  const tools::QtmStream src = tools::qtmStreamFromFile(readC3d((root / "../data/c3d/Qualisys.c3d").string()));
  for (const char* comp : {"3D", "3DRes", "3DNoLabels"}) {
    tools::FakeQtmSession session(src, std::string(comp) == "3DRes", 120);
    Bytes b = tools::FakeQtmSession::greeting();
    for (const std::string& c :
         std::vector<std::string>{"Version 1.25", "GetParameters 3D", std::string("StreamFrames AllFrames ") + comp}) {
      const auto cmd = encodeQtmString(QtmPacketType::kCommand, c);
      session.onBytes(cmd.data(), cmd.size(), b);
    }
    while (session.streaming()) {
      const auto f = session.nextFrame();
      b.insert(b.end(), f.begin(), f.end());
    }
    run(
        std::string("qtm_") + comp, [] { return std::make_unique<QtmDecoder>(MocapDeviceConfig{}); }, b);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mocart-driver-golden: fingerprint the device decoders on the committed seeds, compare"};
  std::string check, write, root = MOCART_FUZZ_DIR;
  app.add_option("--check", check, "committed fingerprint to compare with (exit 1 on any difference)");
  app.add_option("--write", write, "write the fingerprint here");
  app.add_option("--fuzz-dir", root, "tests/fuzz of the source tree (corpus/, regressions/)");
  MOCART_PARSE(app, argc, argv);
  setupLogging("mocart-driver-golden");
  return guardedMain([&] {
    std::vector<std::string> lines;
    decoderSeeds(lines, root);
    parserSeeds(lines, root);
    markerFiles(lines, root);
    fakeDevices(lines, root);
    std::string text = "# mocart driver golden: input decoder, then per channel n= fnv64= / counters\n";
    for (const auto& l : lines) text += l + "\n";
    return golden::writeOrCheck(text, check, write);
  });
}
