// The dtof tool knowing a layout it was not built with: register the 2x2
// mosaic (mosaic2x2.hpp), then hand the command line to the tool. Every
// command then takes it like a built-in layout, e.g.
//   dtof_mosaic_tool simulate --scene target --preset pmd19k --plan quadrature
//       --layout mosaic2x2 --out cap
//   dtof_mosaic_tool info cap
//   dtof_mosaic_tool reconstruct cap --out result
//   dtof_mosaic_tool capture --camera sim --layout mosaic2x2 ... (with the drivers)
#include <dtof/layout/registry.hpp>

#include "commands.hpp" // dtof::tool::run, from the dtof_tool_cli library
#include "mosaic2x2.hpp"

int main(int argc, char** argv) {
    dtof::layout_registry::global().add<mosaic2x2>();
    return dtof::tool::run(argc, argv);
}
