// mocart-fake-qtm: a fake Qualisys QTM real-time server (little-endian protocol) on a local TCP port. It answers
// the handshake (greeting, Version, GetParameters 3D) and streams a simulated scenario or a recorded C3D/TRC file
// as 3D, 3DRes or 3DNoLabels frames (protocol/fake_qtm_server.hpp). For tests and for trying the mocap driver
// without a QTM computer.
#include "fake_qtm_server.hpp"

#include "mocart/cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"mocart-fake-qtm: a fake QTM real-time server on a local TCP port"};
  mocart::tools::FakeQtmOptions o;
  std::string scenario = "straight_20m", c3d, trc, config;
  uint64_t seed = 1;
  app.add_option("--port", o.port, "TCP port (0 = any free port, printed)");
  app.add_option("--bind", o.bind, "address to listen on (only local addresses: it is a test server)");
  app.add_option("--sim", scenario, "stream a simulated scenario's markers (cart frame)");
  app.add_option("--seed", seed, "simulation seed");
  app.add_option("--config", config, "session config for --sim (its sim.mocap rate and extra markers, sim.scene)")
      ->check(CLI::ExistingFile);
  app.add_option("--c3d", c3d, "stream a C3D file")->check(CLI::ExistingFile);
  app.add_option("--trc", trc, "stream a TRC file")->check(CLI::ExistingFile);
  app.add_option("--frames", o.max_frames, "stream at most this many frames per session (0 = all)");
  app.add_option("--speed", o.speed, "stream at this multiple of the frame rate")->check(CLI::PositiveNumber);
  app.add_flag("--extra-component", o.extra_component, "add an unknown component to every frame (clients skip it)");
  app.add_flag("--once", o.once, "exit after the first client disconnects");
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-fake-qtm");
  mocart::installStopHandler();
  return mocart::guardedMain([&] {
    mocart::tools::QtmStream src;
    try {
      src = !c3d.empty()   ? mocart::tools::qtmStreamFromFile(mocart::drivers::readC3d(c3d))
            : !trc.empty() ? mocart::tools::qtmStreamFromFile(mocart::drivers::readTrc(trc))
                           : mocart::tools::qtmStreamFromScenario(scenario, seed, config);
    } catch (const mocart::drivers::MarkerFileError& e) {
      throw mocart::InputError(e.what());
    }
    return mocart::tools::runFakeQtm(src, o);
  });
}
