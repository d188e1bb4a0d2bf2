// The shared body of a driver process: options, config, source, publish loop, STATUS, clean stop.
#pragma once

namespace mocart::drivers {

enum class DriverKind { kEncoders, kGyro, kMocap };

/// Runs a driver process; returns the process exit code.
int driverMain(DriverKind kind, int argc, char** argv);

}  // namespace mocart::drivers
