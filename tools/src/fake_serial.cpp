// mocart-fake-serial: a fake serial device on a pseudo-terminal, writing real frames of a device protocol, for
// testing drivers without hardware (protocol/fake_serial_device.hpp). The slave side appears at --link (like a udev
// symlink). SIGUSR1 "unplugs" the device: the pty is closed, the link removed, and after --replug-delay a new pty
// appears at the same link.
#include "fake_serial_device.hpp"

#include "mocart/cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"mocart-fake-serial: a fake device on a pseudo-terminal"};
  mocart::tools::FakeSerialOptions o;
  mocart::tools::FakeSerialRun r;
  app.add_option("--protocol", o.protocol, "kvh_format_a | dsp3000 | mcu")
      ->check(CLI::IsMember({"kvh_format_a", "dsp3000", "mcu"}));
  app.add_option("--link", r.link, "path of the symlink to the pty slave (what the driver opens)")->required();
  app.add_option("--rate", o.rate, "frames per second")->check(CLI::PositiveNumber);
  app.add_option("--count", r.count, "stop after this many frames (0 = until stopped)");
  app.add_option("--yaw-rate", o.yaw_rate, "gyro: constant yaw rate, rad/s");
  app.add_option("--speed", o.speed_mps, "encoders: cart speed, m/s (both wheels, 4096 counts per 0.2032 m wheel)");
  app.add_option("--replug-delay", r.replug_delay_s, "seconds unplugged after SIGUSR1");
  app.add_option("--command-log", r.command_log, "append every byte the driver sends to this file");
  app.add_option("--burst", r.burst, "frames per write: N frames written together every N periods (default 1)")
      ->check(CLI::Range(1, 1000));
  app.add_option("--garbage-every", o.garbage_every, "kvh_format_a: 1..20 random bytes after every Nth frame");
  app.add_option("--bad-crc-every", o.bad_crc_every,
                 "kvh_format_a: every Nth frame is sent with a wrong CRC (its sequence number is lost; 0 = none)");
  app.add_option("--seed", o.seed, "seed of the garbage bytes");
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-fake-serial");
  mocart::installStopHandler();
  return mocart::guardedMain([&] { return mocart::tools::runFakeSerial(o, r); });
}
