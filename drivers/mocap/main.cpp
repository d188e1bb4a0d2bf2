// mocart-mocap: the mocap driver process (docs/devices.md, docs/processes.md).
#include "mocart/drivers/driver_main.hpp"

int main(int argc, char** argv) { return mocart::drivers::driverMain(mocart::drivers::DriverKind::kMocap, argc, argv); }
