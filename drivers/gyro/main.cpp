// mocart-gyro: the gyro driver process (docs/devices.md, docs/processes.md).
#include "mocart/drivers/driver_main.hpp"

int main(int argc, char** argv) { return mocart::drivers::driverMain(mocart::drivers::DriverKind::kGyro, argc, argv); }
