#include <cstdio>
#include <dtof/drivers/cli.hpp>
#include <iostream>
#include <sstream>

int main() {
    std::ostringstream out, err;
    const int rc = dtof::drivers::run_devices(out, err); // no devices here: says so, returns 0
    std::printf("dtof drivers consumer (drivers: exit %d)\n", rc);
    std::cout << out.str() << err.str();
    return rc;
}
